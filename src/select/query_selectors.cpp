#include <cmath>
#include <limits>
#include <optional>

#include "alcal/core/error.hpp"
#include "alcal/select/query_selector.hpp"
#include "design_selection.hpp"
#include "selection_checks.hpp"

namespace alcal {

namespace {

Eigen::VectorXd uniform_in_box(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, Rng& rng) {
  Eigen::VectorXd q(lo.size());
  for (Eigen::Index j = 0; j < lo.size(); ++j) q[j] = rng.uniform(lo[j], hi[j]);
  return q;
}

// The reference set T ∪ B of GSx and iGS, in scaled inputs and standardized labels.
struct References {
  Eigen::MatrixXd X;  // d × m
  Eigen::MatrixXd Y;  // 7 × m (iGS only)
  Eigen::Index m = 0;
  void add(const Eigen::VectorXd& x, const Eigen::VectorXd* y) {
    if (m == X.cols()) {
      X.conservativeResize(x.size(), std::max<Eigen::Index>(16, 2 * m));
      if (y) Y.conservativeResize(y->size(), X.cols());
    }
    X.col(m) = x;
    if (y) Y.col(m) = *y;
    ++m;
  }
};

}  // namespace

Selection synthesize_queries(const QueryOptions& o, const Eigen::VectorXd& lower,
                             const Eigen::VectorXd& upper, const SelectionInputs& in,
                             Eigen::Index k, Rng& rng) {
  const Eigen::Index dof = lower.size();
  if (k < 1) throw ConfigError("batch size k = " + std::to_string(k) + "; must be >= 1");
  if (upper.size() != dof)
    throw ConfigError("synthesize_queries: lower and upper bounds differ in size");
  check_selection_inputs(o.method, in, dof, o.input_scale, "the robot");
  if (o.method == Method::McdDiverse)
    throw ConfigError(
        "mcd-diverse is a pool-mode selector (query mode synthesizes one point at a time; use "
        "mcd)");
  const BoxMinimizer minimize = o.minimizer ? o.minimizer : BoxMinimizer(direct_minimize);
  if (is_design_method(o.method))
    return synthesize_by_design(o, minimize, lower, upper, in, k, rng);
  const bool igs = o.method == Method::Igs;
  auto scaled = [&](const Eigen::VectorXd& q) -> Eigen::VectorXd {
    return o.input_scale.size() ? Eigen::VectorXd(q.cwiseProduct(o.input_scale)) : q;
  };
  References refs;
  if (in.labeled_Q)
    for (Eigen::Index t = 0; t < in.labeled_Q->cols(); ++t) {
      const Eigen::VectorXd y =
          igs ? in.model->standardized_label(in.labeled_Q->col(t).data(), in.labeled_Y->col(t))
              : Eigen::VectorXd();
      refs.add(scaled(in.labeled_Q->col(t)), igs ? &y : nullptr);
    }
  Selection s;
  s.Q.resize(dof, k);
  if (igs) s.Y.resize(7, k);
  // Scratch of the objectives, allocated once per batch.
  const int T = o.mc_passes;
  std::optional<MlpWorkspace<float>> workspace;
  if (in.model) workspace.emplace(in.model->net, std::max(1, T));
  Eigen::MatrixXf xin(in.model ? in.model->net.input_size() : dof, std::max(1, T));
  std::vector<std::uint64_t> pass_ids(std::size_t(std::max(1, T)));
  for (int t = 0; t < T; ++t) pass_ids[std::size_t(t)] = std::uint64_t(t);
  const std::uint64_t mc_key = o.method == Method::Mcd ? rng.key() : 0;
  auto standardized_input = [&](const Eigen::VectorXd& q, Eigen::Index col) {
    in.model->standardized_input(q.data(), xin.col(col).data());
  };
  for (Eigen::Index i = 0; i < k; ++i) {
    Eigen::VectorXd q;
    const bool first_random = (o.method == Method::Gsx || igs) && refs.m == 0;
    if (o.method == Method::Random || first_random) {
      q = uniform_in_box(lower, upper, rng);
    } else {
      Objective utility;
      if (o.method == Method::Gsx) {
        utility = [&](const Eigen::VectorXd& th) {
          const Eigen::VectorXd x = scaled(th);
          double m = std::numeric_limits<double>::infinity();
          for (Eigen::Index r = 0; r < refs.m; ++r)
            m = std::min(m, (refs.X.col(r) - x).squaredNorm());
          return -std::sqrt(m);
        };
      } else if (igs) {
        utility = [&](const Eigen::VectorXd& th) {
          standardized_input(th, 0);
          in.model->net.forward(xin.data(), 1, nullptr, nullptr, *workspace);
          const Eigen::VectorXd f = workspace->output(1).col(0).cast<double>();
          const Eigen::VectorXd x = scaled(th);
          double m = std::numeric_limits<double>::infinity();
          for (Eigen::Index r = 0; r < refs.m; ++r)
            m = std::min(m, (refs.X.col(r) - x).squaredNorm() * (refs.Y.col(r) - f).squaredNorm());
          return -std::sqrt(m);
        };
      } else {  // McD: T passes as T columns, column t with the mask of pass t of this query
        const DropoutKey key{counter_hash(mc_key, std::uint64_t(i), 0, 0), 0};
        utility = [&, key](const Eigen::VectorXd& th) {
          for (int t = 0; t < T; ++t) standardized_input(th, t);
          in.model->net.forward(xin.data(), T, &key, pass_ids.data(), *workspace);
          const auto out = workspace->output(T);
          double sum = 0;
          for (Eigen::Index r = 0; r < out.rows(); ++r) {
            const double mean = out.row(r).cast<double>().mean();
            sum += std::sqrt((out.row(r).cast<double>().array() - mean).square().sum() /
                             double(T - 1));
          }
          return -sum;
        };
      }
      if (o.movement_penalty > 0) {
        const bool has_prev = i > 0 || (in.labeled_Q && in.labeled_Q->cols() > 0);
        if (has_prev) {
          const Eigen::VectorXd prev =
              i > 0 ? Eigen::VectorXd(s.Q.col(i - 1))
                    : Eigen::VectorXd(in.labeled_Q->col(in.labeled_Q->cols() - 1));
          utility = [base = std::move(utility), prev,
                     lambda = o.movement_penalty](const Eigen::VectorXd& th) {
            return base(th) + lambda * (th - prev).norm();  // minimized: -(u - λ·d)
          };
        }
      }
      q = minimize(utility, lower, upper, o.direct).x;
    }
    s.Q.col(i) = q;
    s.indices.push_back(-1);
    if (igs) {
      const Vector7d pose = in.labeler->label(-1, q.data());
      s.Y.col(i) = pose;
      const Eigen::VectorXd y = in.model->standardized_label(q.data(), pose);
      refs.add(scaled(q), &y);
    } else if (o.method == Method::Gsx) {
      refs.add(scaled(q), nullptr);
    }
  }
  return s;
}

}  // namespace alcal
