#include "design_selection.hpp"

#include <algorithm>
#include <string>

#include "alcal/core/error.hpp"
#include "alcal/select/greedy_design.hpp"

namespace alcal {

FeatureMap feature_map_from_string(const std::string& s) {
  if (s == "auto") return FeatureMap::Auto;
  if (s == "jacobian") return FeatureMap::Jacobian;
  throw ConfigError("unknown feature map '" + s + "' (valid: auto, jacobian)");
}

std::string to_string(FeatureMap f) {
  switch (f) {
    case FeatureMap::Auto:
      return "auto";
    case FeatureMap::Jacobian:
      return "jacobian";
  }
  return "?";
}

void validate(const DesignSettings& d) {
  if (!(d.ridge > 0))
    throw ConfigError("DesignSettings::ridge = " + std::to_string(d.ridge) + "; must be > 0");
  if (d.bait_targets < 0)
    throw ConfigError("DesignSettings::bait_targets = " + std::to_string(d.bait_targets) +
                      "; must be >= 0");
  if (d.basis_sample < 1)
    throw ConfigError("DesignSettings::basis_sample = " + std::to_string(d.basis_sample) +
                      "; must be >= 1");
  validate(d.jacobian);
}

namespace {

// Every s-th column of Q, at most m of them: a deterministic spread over the candidates.
Eigen::MatrixXd strided(const Eigen::MatrixXd& Q, Eigen::Index m) {
  const Eigen::Index n = std::min(m, Q.cols());
  Eigen::MatrixXd S(Q.rows(), n);
  for (Eigen::Index i = 0; i < n; ++i) S.col(i) = Q.col(i * Q.cols() / n);
  return S;
}

JacobianFeatures linearize(Method method, const DesignSettings& d, const SelectionInputs& in,
                           const Eigen::MatrixXd& basis_q) {
  validate(d);
  if (!in.kinematics)
    throw ConfigError(
        to_string(method) + " with " + to_string(d.features) +
        " features needs a kinematic model to linearize (a DH robot: model kind dh or hybrid)");
  return JacobianFeatures(*in.kinematics, basis_q, d.jacobian);
}

// The rows of every measured configuration.
Eigen::MatrixXd measured_rows(const JacobianFeatures& jf, const SelectionInputs& in) {
  if (!in.labeled_Q || in.labeled_Q->cols() == 0) return Eigen::MatrixXd(0, jf.rank());
  return jf.features(*in.labeled_Q).Phi;
}

// bait's target: the mean ΦᵀΦ over m candidates drawn without replacement (all if m is 0
// or at least N).
Eigen::MatrixXd target_moment(const BlockFeatures& f, Eigen::Index m, Rng& rng) {
  const Eigen::Index n = f.candidates(), p = f.dimension();
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(p, p);
  if (m == 0 || m >= n) {
    W.selfadjointView<Eigen::Lower>().rankUpdate(f.Phi.transpose());
  } else {
    std::vector<Eigen::Index> idx(static_cast<std::size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i) idx[std::size_t(i)] = i;
    for (Eigen::Index i = 0; i < m; ++i) {  // partial Fisher–Yates
      const auto j = i + Eigen::Index(rng.below(std::uint64_t(n - i)));
      std::swap(idx[std::size_t(i)], idx[std::size_t(j)]);
    }
    std::sort(idx.begin(), idx.begin() + m);
    for (Eigen::Index i = 0; i < m; ++i)
      W.selfadjointView<Eigen::Lower>().rankUpdate(f.block(idx[std::size_t(i)]).transpose());
  }
  W = W.selfadjointView<Eigen::Lower>();
  return W / double(m == 0 || m >= n ? n : m);
}

GreedyDesignOptions design_options(Method m, const DesignSettings& d, int threads) {
  GreedyDesignOptions o;
  o.criterion = m == Method::Bait ? DesignCriterion::Bait : DesignCriterion::MaxDet;
  o.ridge = d.ridge;
  o.threads = threads;
  return o;
}

}  // namespace

Selection select_by_design(const SelectorOptions& o, Pool& pool, const SelectionInputs& in,
                           Eigen::Index k, Rng& rng) {
  const Eigen::MatrixXd& Q = pool.candidates();
  const JacobianFeatures jf = linearize(o.method, o.design, in, strided(Q, o.design.basis_sample));
  const BlockFeatures f = jf.features(Q, o.threads);
  const Eigen::MatrixXd W =
      o.method == Method::Bait ? target_moment(f, o.design.bait_targets, rng) : Eigen::MatrixXd();
  GreedyDesign design(design_options(o.method, o.design, o.threads), f, measured_rows(jf, in), W);
  std::vector<std::uint8_t> taken(std::size_t(pool.size()));
  for (Eigen::Index n = 0; n < pool.size(); ++n) taken[std::size_t(n)] = pool.taken(n) ? 1 : 0;
  const bool has_prev = in.labeled_Q && in.labeled_Q->cols() > 0;
  const Eigen::VectorXd prev =
      has_prev ? Eigen::VectorXd(in.labeled_Q->col(in.labeled_Q->cols() - 1)) : Eigen::VectorXd();
  Selection s;
  s.indices = greedy_picks(design, taken, k, o.movement_penalty, &Q, has_prev ? &prev : nullptr);
  for (Eigen::Index n : s.indices) pool.take(n);
  return s;
}

Selection synthesize_by_design(const QueryOptions& o, const BoxMinimizer& minimize,
                               const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                               const SelectionInputs& in, Eigen::Index k, Rng& rng) {
  // A seeded uniform sample of the box stands in for the pool where one is needed: the
  // identifiable subspace, the ridge's scale and bait's target.
  const Eigen::Index m = std::max<Eigen::Index>(o.design.basis_sample, o.design.bait_targets);
  Eigen::MatrixXd sample(lower.size(), m);
  for (Eigen::Index c = 0; c < m; ++c)
    for (Eigen::Index j = 0; j < lower.size(); ++j) sample(j, c) = rng.uniform(lower[j], upper[j]);
  const JacobianFeatures jf =
      linearize(o.method, o.design, in, strided(sample, o.design.basis_sample));
  const BlockFeatures f = jf.features(sample);
  const Eigen::MatrixXd W = o.method == Method::Bait ? target_moment(f, 0, rng) : Eigen::MatrixXd();
  GreedyDesign design(design_options(o.method, o.design, 1), f, measured_rows(jf, in), W);
  Selection s;
  s.Q.resize(lower.size(), k);
  const bool has_prev = in.labeled_Q && in.labeled_Q->cols() > 0;
  Eigen::VectorXd prev =
      has_prev ? Eigen::VectorXd(in.labeled_Q->col(in.labeled_Q->cols() - 1)) : Eigen::VectorXd();
  for (Eigen::Index i = 0; i < k; ++i) {
    const bool penalized = o.movement_penalty > 0 && prev.size();
    const Objective negative_gain = [&](const Eigen::VectorXd& q) {
      const double g = design.gain_of_block(jf.block(q.data()));
      return -(g - (penalized ? o.movement_penalty * (q - prev).norm() : 0.0));
    };
    const Eigen::VectorXd q = minimize(negative_gain, lower, upper, o.direct).x;
    s.Q.col(i) = q;
    s.indices.push_back(-1);
    design.add_block(jf.block(q.data()));
    prev = q;
  }
  return s;
}

}  // namespace alcal
