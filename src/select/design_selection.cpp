#include "design_selection.hpp"

#include <algorithm>
#include <limits>
#include <optional>
#include <string>

#include "alcal/core/error.hpp"
#include "alcal/select/greedy_design.hpp"
#include "alcal/select/lcmd.hpp"
#include "alcal/select/method_registry.hpp"
#include "alcal/select/model_robust.hpp"
#include "alcal/select/network_features.hpp"

namespace alcal {

FeatureMap feature_map_from_string(const std::string& s) {
  if (s == "auto") return FeatureMap::Auto;
  if (s == "jacobian") return FeatureMap::Jacobian;
  if (s == "grad") return FeatureMap::Grad;
  if (s == "last") return FeatureMap::Last;
  if (s == "combined") return FeatureMap::Combined;
  throw ConfigError("unknown feature map '" + s +
                    "' (valid: auto, jacobian, grad, last, combined)");
}

std::string to_string(FeatureMap f) {
  switch (f) {
    case FeatureMap::Auto:
      return "auto";
    case FeatureMap::Jacobian:
      return "jacobian";
    case FeatureMap::Grad:
      return "grad";
    case FeatureMap::Last:
      return "last";
    case FeatureMap::Combined:
      return "combined";
  }
  return "?";
}

void validate(const DesignSettings& d) {
  if (!(d.ridge > 0)) throw FieldError("ridge", " = " + std::to_string(d.ridge) + "; must be > 0");
  if (d.bait_targets < 0)
    throw FieldError("bait_targets", " = " + std::to_string(d.bait_targets) + "; must be >= 0");
  if (d.basis_sample < 1)
    throw FieldError("basis_sample", " = " + std::to_string(d.basis_sample) + "; must be >= 1");
  if (d.sketch_dim < 1)
    throw FieldError("sketch_dim", " = " + std::to_string(d.sketch_dim) + "; must be >= 1");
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

// The feature map of one selection: what it needs from the inputs, checked, and the
// blocks of any configurations.
class FeatureSource {
 public:
  FeatureSource(Method method, const DesignSettings& d, const SelectionInputs& in,
                const Eigen::MatrixXd& basis_q)
      : map_(d.features) {
    validate(d);
    const bool kinematic = in.kinematics || in.measurements;
    if (map_ == FeatureMap::Auto && !kinematic && !in.model)
      throw ConfigError(to_string(method) +
                        " with auto features needs a kinematic model (jacobian) or a network "
                        "(grad)");
    if (map_ == FeatureMap::Auto) map_ = kinematic ? FeatureMap::Jacobian : FeatureMap::Grad;
    const std::string what = to_string(method) + " with " + to_string(map_) + " features";
    const bool jacobian = map_ == FeatureMap::Jacobian || map_ == FeatureMap::Combined;
    if (jacobian && !kinematic)
      throw ConfigError(what +
                        " needs a kinematic model to linearize (a DH robot: model kind dh or "
                        "hybrid)");
    if (map_ == FeatureMap::Combined && in.measurements)
      throw ConfigError(what + " is for pose measurements of a hybrid model, not a sensor cell's");
    if (map_ != FeatureMap::Jacobian && !in.model)
      throw ConfigError(what + " needs a network (model kind mlp or hybrid)");
    if (map_ == FeatureMap::Combined && !in.model->base)
      throw ConfigError(what + " needs a hybrid model (a correction network over a DH model)");
    if (jacobian && in.measurements)
      mf_.emplace(*in.measurements, basis_q);
    else if (jacobian)
      jf_.emplace(*in.kinematics, basis_q, d.jacobian);
    model_ = in.model;
    if (map_ == FeatureMap::Grad || map_ == FeatureMap::Combined) {
      GradientSketchOptions so;
      so.dimension = d.sketch_dim;
      sketch_.emplace(in.model->net.config(), so);
    }
    sigma_pos_ = d.jacobian.position_sigma_mm;
    sigma_rot_ = d.jacobian.rotation_sigma_rad;
    if (map_ == FeatureMap::Combined) {
      // Each part's prior scaled so that both carry the same information on the basis
      // sample: otherwise the p sketch columns outweigh the r DH directions by scale alone.
      const double j = jf_->features(basis_q).Phi.squaredNorm();
      const double g =
          sketch_->physical_features(*model_, basis_q, sigma_pos_, sigma_rot_).Phi.squaredNorm();
      grad_scale_ = g > 0 ? std::sqrt(j / g) : 1.0;
    }
  }

  BlockFeatures features(const Eigen::MatrixXd& Q, int threads) const {
    switch (map_) {
      case FeatureMap::Grad:
        return sketch_->features(*model_, Q, threads);
      case FeatureMap::Last:
        return last_layer_features(*model_, Q, threads);
      case FeatureMap::Combined: {
        const BlockFeatures J = jf_->features(Q, threads);
        const BlockFeatures G =
            sketch_->physical_features(*model_, Q, sigma_pos_, sigma_rot_, threads);
        BlockFeatures f;
        f.rows_per_candidate = 6;
        f.Phi.resize(J.Phi.rows(), J.Phi.cols() + G.Phi.cols());
        f.Phi << J.Phi, grad_scale_ * G.Phi;
        return f;
      }
      default:
        return mf_ ? mf_->features(Q, threads) : jf_->features(Q, threads);
    }
  }
  // bait's target features: errors in millimetres, not in units of a tracker's beam
  // ellipsoid (which would weigh the configurations near the tracker more); null: those
  // of features().
  std::optional<BlockFeatures> target_features(const Eigen::MatrixXd& Q, int threads) const {
    if (map_ != FeatureMap::Jacobian || !mf_ || !mf_->by_beam()) return std::nullopt;
    return mf_->features(Q, threads, false);
  }
  Eigen::MatrixXd block(const Eigen::VectorXd& q) const {
    if (map_ == FeatureMap::Jacobian) return mf_ ? mf_->block(q.data()) : jf_->block(q.data());
    return features(q, 1).Phi;
  }
  // The blocks of the measured configurations (none: no rows).
  BlockFeatures measured(const SelectionInputs& in, int threads) const {
    if (in.labeled_Q && in.labeled_Q->cols() > 0) return features(*in.labeled_Q, threads);
    BlockFeatures f = features(Eigen::MatrixXd(basis_dof(in), 0), threads);
    return f;
  }

 private:
  static Eigen::Index basis_dof(const SelectionInputs& in) {
    if (in.measurements) return in.measurements->chain->dof();
    return in.kinematics ? in.kinematics->dof() : in.model->joints();
  }
  FeatureMap map_;
  std::optional<JacobianFeatures> jf_;
  std::optional<MeasurementFeatures> mf_;
  std::optional<GradientSketch> sketch_;
  const Model* model_ = nullptr;
  double sigma_pos_ = 0, sigma_rot_ = 0, grad_scale_ = 1;
};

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

void check_exchange(Method m, const DesignSettings& d) {
  if (d.exchange && !method_info(m).exchange)
    throw ConfigError("the exchange pass (DesignSettings::exchange) is for maxdet and bait, not " +
                      to_string(m));
}

// auto: the regime the measured poses' fit to the kinematic estimate calls for.
RobustDesignPlan robust_plan(const DesignSettings& d, const SelectionInputs& in,
                             const Eigen::MatrixXd& basis_q) {
  if (d.features != FeatureMap::Auto)
    throw ConfigError("auto chooses its own features (the Jacobian, a kernel), not " +
                      to_string(d.features));
  if (in.measurements) {
    const MeasurementDesign& md = *in.measurements;
    if (!md.measured || md.measured->size() == 0) return {};
    return plan_robust_design(measurement_lack_of_fit(md, MeasurementFeatures(md, basis_q).rank()));
  }
  if (!in.kinematics || !in.labeled_Q || in.labeled_Q->cols() == 0) return {};
  const JacobianFeatures jf(*in.kinematics, basis_q, d.jacobian);
  return plan_robust_design(lack_of_fit(*in.kinematics, *in.labeled_Q, *in.labeled_Y,
                                        d.jacobian.position_sigma_mm, d.jacobian.rotation_sigma_rad,
                                        jf.rank()));
}

// The measured configurations (none: dof × 0).
Eigen::MatrixXd measured_configurations(const SelectionInputs& in, Eigen::Index dof) {
  return in.labeled_Q ? *in.labeled_Q : Eigen::MatrixXd(dof, 0);
}

// auto's robust regime in pool mode: k herded pool points (ties to the lowest index).
Selection herd_from_pool(const SelectorOptions& o, const Pool& pool, const SelectionInputs& in,
                         Eigen::Index k) {
  const Eigen::MatrixXd& Q = pool.candidates();
  const KernelFeatures kernel(Q.rowwise().minCoeff(), Q.rowwise().maxCoeff());
  const Eigen::MatrixXd Psi = kernel.of(Q);
  const Eigen::MatrixXd measured = measured_configurations(in, Q.rows());
  KernelHerding herding(Psi, kernel.of(measured));
  std::vector<std::uint8_t> taken(std::size_t(pool.size()));
  for (Eigen::Index n = 0; n < pool.size(); ++n) taken[std::size_t(n)] = pool.taken(n) ? 1 : 0;
  Eigen::VectorXd prev =
      measured.cols() ? Eigen::VectorXd(measured.col(measured.cols() - 1)) : Eigen::VectorXd();
  Selection s;
  for (Eigen::Index j = 0; j < k; ++j) {
    const Eigen::VectorXd value = herding.scores(Psi);
    Eigen::Index best = -1;
    double best_value = -std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < Q.cols(); ++i) {
      if (taken[std::size_t(i)]) continue;
      const double v = value[i] - (o.movement_penalty > 0 && prev.size()
                                       ? o.movement_penalty * (Q.col(i) - prev).norm()
                                       : 0.0);
      if (v > best_value) best_value = v, best = i;
    }
    if (best < 0) throw ConfigError("auto: no candidate has a finite herding score");
    taken[std::size_t(best)] = 1;
    herding.add(Psi.col(best));
    prev = Q.col(best);
    s.indices.push_back(best);
  }
  return s;
}

// auto's robust regime in query mode: each pick maximizes the herding score over the box
// (DIRECT), the uniform sample of the box standing for the distribution to match.
Selection herd_in_box(const QueryOptions& o, const BoxMinimizer& minimize,
                      const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                      const Eigen::MatrixXd& sample, const SelectionInputs& in, Eigen::Index k) {
  const KernelFeatures kernel(lower, upper);
  const Eigen::MatrixXd measured = measured_configurations(in, lower.size());
  KernelHerding herding(kernel.of(sample), kernel.of(measured));
  Eigen::VectorXd prev =
      measured.cols() ? Eigen::VectorXd(measured.col(measured.cols() - 1)) : Eigen::VectorXd();
  Selection s;
  s.Q.resize(lower.size(), k);
  for (Eigen::Index j = 0; j < k; ++j) {
    const Objective negative_score = [&](const Eigen::VectorXd& q) {
      const double penalty =
          o.movement_penalty > 0 && prev.size() ? o.movement_penalty * (q - prev).norm() : 0.0;
      return -(herding.score(kernel.at(q.data())) - penalty);
    };
    const Eigen::VectorXd q = minimize(negative_score, lower, upper, o.direct).x;
    s.Q.col(j) = q;
    s.indices.push_back(-1);
    herding.add(kernel.at(q.data()));
    prev = q;
  }
  return s;
}

}  // namespace

Selection select_by_design(const SelectorOptions& o, Pool& pool, const SelectionInputs& in,
                           Eigen::Index k, Rng& rng) {
  check_exchange(o.method, o.design);
  const Eigen::MatrixXd& Q = pool.candidates();
  if (o.method == Method::Auto) {
    const RobustDesignPlan plan = robust_plan(o.design, in, strided(Q, o.design.basis_sample));
    Selection s;
    if (plan.regime == DesignRegime::Parametric) {
      SelectorOptions maxdet = o;
      maxdet.method = Method::MaxDet;
      s = select_by_design(maxdet, pool, in, k, rng);
    } else {
      s = herd_from_pool(o, pool, in, k);
      for (Eigen::Index n : s.indices) pool.take(n);
    }
    s.plan = plan;
    return s;
  }
  const FeatureSource source(o.method, o.design, in, strided(Q, o.design.basis_sample));
  const BlockFeatures f = source.features(Q, o.threads);
  const BlockFeatures measured = source.measured(in, o.threads);
  std::vector<std::uint8_t> taken(std::size_t(pool.size()));
  for (Eigen::Index n = 0; n < pool.size(); ++n) taken[std::size_t(n)] = pool.taken(n) ? 1 : 0;
  const bool has_prev = in.labeled_Q && in.labeled_Q->cols() > 0;
  const Eigen::VectorXd prev =
      has_prev ? Eigen::VectorXd(in.labeled_Q->col(in.labeled_Q->cols() - 1)) : Eigen::VectorXd();
  Selection s;
  if (o.method == Method::Lcmd) {
    Lcmd lcmd(f, measured, o.threads);
    s.indices = lcmd_picks(lcmd, taken, k, o.movement_penalty, &Q, has_prev ? &prev : nullptr);
  } else {
    Eigen::MatrixXd W;
    if (o.method == Method::Bait) {
      const auto target = source.target_features(Q, o.threads);
      W = target_moment(target ? *target : f, o.design.bait_targets, rng);
    }
    GreedyDesignOptions go = design_options(o.method, o.design, o.threads);
    // Lazy recomputes only the candidates near the top, each at most at the cost an eager
    // update spends on every candidate (measured in bench/); a penalty that moves with
    // the previous pick, or an exchange pass, needs every gain current.
    go.lazy = !o.design.exchange && !(o.movement_penalty > 0);
    GreedyDesign design(go, f, measured.Phi, W);
    s.indices = greedy_picks(design, taken, k, o.movement_penalty, &Q, has_prev ? &prev : nullptr);
    if (o.design.exchange) exchange_picks(design, taken, s.indices);
  }
  for (Eigen::Index n : s.indices) pool.take(n);
  return s;
}

Selection synthesize_by_design(const QueryOptions& o, const BoxMinimizer& minimize,
                               const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                               const SelectionInputs& in, Eigen::Index k, Rng& rng) {
  check_exchange(o.method, o.design);
  const Rng before_sample = rng;  // auto's parametric batch is maxdet's with the same stream
  // A seeded uniform sample of the box stands in for the pool where one is needed: the
  // identifiable subspace, the ridge's scale, bait's target and lcmd's clusters.
  const Eigen::Index m = std::max<Eigen::Index>(o.design.basis_sample, o.design.bait_targets);
  Eigen::MatrixXd sample(lower.size(), m);
  for (Eigen::Index c = 0; c < m; ++c)
    for (Eigen::Index j = 0; j < lower.size(); ++j) sample(j, c) = rng.uniform(lower[j], upper[j]);
  if (o.method == Method::Auto) {
    const RobustDesignPlan plan = robust_plan(o.design, in, strided(sample, o.design.basis_sample));
    Selection s;
    if (plan.regime == DesignRegime::Parametric) {
      QueryOptions maxdet = o;
      maxdet.method = Method::MaxDet;
      rng = before_sample;
      s = synthesize_by_design(maxdet, minimize, lower, upper, in, k, rng);
    } else {
      s = herd_in_box(o, minimize, lower, upper, sample, in, k);
    }
    s.plan = plan;
    return s;
  }
  const FeatureSource source(o.method, o.design, in, strided(sample, o.design.basis_sample));
  const BlockFeatures f = source.features(sample, 1);
  const BlockFeatures measured = source.measured(in, 1);
  Selection s;
  s.Q.resize(lower.size(), k);
  const bool has_prev = in.labeled_Q && in.labeled_Q->cols() > 0;
  Eigen::VectorXd prev =
      has_prev ? Eigen::VectorXd(in.labeled_Q->col(in.labeled_Q->cols() - 1)) : Eigen::VectorXd();
  auto penalty = [&](const Eigen::VectorXd& q) {
    return o.movement_penalty > 0 && prev.size() ? o.movement_penalty * (q - prev).norm() : 0.0;
  };
  if (o.method == Method::Lcmd) {
    // Each pick: the configuration farthest from its centre among those whose nearest
    // centre is that of the sample's largest cluster.
    Lcmd lcmd(f, measured, 1);
    const std::vector<std::uint8_t> none(std::size_t(f.candidates()), 0);
    for (Eigen::Index i = 0; i < k; ++i) {
      const Eigen::Index cluster = lcmd.largest_cluster(none);
      const Objective negative_value = [&](const Eigen::VectorXd& q) {
        const auto [d, c] = lcmd.nearest(source.block(q));
        return -((c == cluster ? d : 0.0) - penalty(q));
      };
      Eigen::VectorXd q = minimize(negative_value, lower, upper, o.direct).x;
      // The value is 0 outside the cluster's cell, and once the cells are small DIRECT
      // can miss this one and return the same point again: the sample's own best member of
      // the cluster is then the pick (as in pool mode on the sample).
      const Eigen::Index member =
          lcmd.next(none, o.movement_penalty, &sample, prev.size() ? &prev : nullptr);
      if (member >= 0 && negative_value(sample.col(member)) < negative_value(q))
        q = sample.col(member);
      s.Q.col(i) = q;
      s.indices.push_back(-1);
      lcmd.add_block(source.block(q));
      prev = q;
    }
    return s;
  }
  Eigen::MatrixXd W;
  if (o.method == Method::Bait) {
    const auto target = source.target_features(sample, 1);
    W = target_moment(target ? *target : f, 0, rng);
  }
  GreedyDesignOptions go = design_options(o.method, o.design, 1);
  go.lazy = !o.design.exchange;  // the gains of the sample are never read here
  GreedyDesign design(go, f, measured.Phi, W);
  for (Eigen::Index i = 0; i < k; ++i) {
    const Objective negative_gain = [&](const Eigen::VectorXd& q) {
      return -(design.gain_of_block(source.block(q)) - penalty(q));
    };
    const Eigen::VectorXd q = minimize(negative_gain, lower, upper, o.direct).x;
    s.Q.col(i) = q;
    s.indices.push_back(-1);
    design.add_block(source.block(q));
    prev = q;
  }
  if (o.design.exchange) {
    // One exchange pass: each synthesized point out, DIRECT again, the better one back in.
    for (Eigen::Index i = 0; i < k; ++i) {
      const Eigen::VectorXd old = s.Q.col(i);
      design.remove_block(source.block(old));
      const Objective negative_gain = [&](const Eigen::VectorXd& q) {
        return -design.gain_of_block(source.block(q));
      };
      const Eigen::VectorXd q = minimize(negative_gain, lower, upper, o.direct).x;
      if (design.gain_of_block(source.block(q)) > design.gain_of_block(source.block(old)))
        s.Q.col(i) = q;
      design.add_block(source.block(s.Q.col(i)));
    }
  }
  return s;
}

}  // namespace alcal
