#include "alcal/calib/calibration.hpp"

#include <chrono>
#include <cmath>
#include <map>
#include <optional>

#include "alcal/calib/measured_set.hpp"
#include "alcal/calib/model_strategy.hpp"
#include "alcal/core/error.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/model/model.hpp"
#include "alcal/nn/mc_dropout.hpp"
#include "alcal/select/batch.hpp"
#include "alcal/select/method_registry.hpp"
#include "alcal/select/route.hpp"

namespace alcal {

void validate(const CalibrationConfig& c) {
  auto fail = [](const std::string& field, const std::string& value, const std::string& why) {
    throw FieldError(field, " = " + value + "; " + why);
  };
  validate_member("schedule", [&] { validate(c.schedule); });
  const Method method = c.selection.method;
  const ModelKind kind = c.model.kind;
  if (kind == ModelKind::Dh && method_info(method).needs_network) {
    fail("selection.method", to_string(method),
         "model kind dh has no network to predict with or drop out of: use " +
             method_names_where([](const MethodInfo& m) { return !m.needs_network; }));
  }
  validate_member("selection", [&] { validate(c.selection); });
  if (is_design_method(method) && !method_info(method).own_features) {
    const FeatureMap f = c.selection.design.features;
    const bool wants_dh = f == FeatureMap::Jacobian || f == FeatureMap::Combined;
    const bool wants_net =
        f == FeatureMap::Grad || f == FeatureMap::Last || f == FeatureMap::Combined;
    if (kind == ModelKind::Mlp && wants_dh)
      fail("selection.design.features", to_string(f),
           "model kind mlp has no DH model to linearize: use grad or last (or model kind dh or "
           "hybrid)");
    if (kind == ModelKind::Dh && wants_net)
      fail("selection.design.features", to_string(f),
           "model kind dh has no network: use jacobian (or model kind mlp or hybrid)");
    // auto: jacobian for dh and hybrid, grad for mlp.
    const bool needs_dh = wants_dh || (f == FeatureMap::Auto && kind != ModelKind::Mlp);
    if (kind == ModelKind::Hybrid && !c.model.identifies_dh() && needs_dh)
      fail("selection.design.features", to_string(f),
           "hybrid on the nominal base identifies no DH parameters to design for: use grad or "
           "last");
  }
  const JointErrorShape& joint_errors = c.model.identification.joint_errors;
  validate_member("model.identification.joint_errors", [&] { joint_errors.validate(); });
  if (joint_errors.any() && !c.model.identifies_dh())
    fail(std::string("model.identification.joint_errors.") + asking_field(joint_errors),
         to_string(joint_errors),
         "joint errors (compliance, harmonics) are identified with the DH parameters: model kind "
         "dh, or hybrid on the identified base");
  if (kind == ModelKind::Dh && c.stopping.uncertainty_below > 0)
    fail("stopping.uncertainty_below", std::to_string(c.stopping.uncertainty_below),
         "model kind dh has no MC-dropout uncertainty");
  validate_member("preset", [&] { validate(c.preset); });
  if (c.selection.mode == SelectionMode::Pool)
    validate_member("schedule", [&] { validate_fits_pool(c.schedule, c.selection.pool_size); });
  if (c.threads < 1) fail("threads", std::to_string(c.threads), "must be >= 1");
  validate(c.noise);
  validate_member("stopping", [&] { validate(c.stopping); });
}

void validate_selection(const CalibrationConfig& c) {
  validate_member("selection", [&] { validate(c.selection); });
  validate(c.noise);
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Independent streams of one repetition, so that e.g. the test set does not depend on
// the selector's draws.
enum Stream : std::uint64_t {
  kStandardizer = 1,
  kPretrain,
  kTest,
  kPool,
  kInit,
  kTrain,
  kSelect,
  kNoise
};

// The selection settings pool and query selectors share.
template <class Options>
void set_common(Options& o, const CalibrationConfig& c, Method method,
                const Eigen::VectorXd& scale) {
  o.method = method;
  o.input_scale = scale;
  o.mc_passes = c.preset.mc_passes;
  o.movement_penalty = c.selection.movement_penalty;
  o.design = c.selection.design;
  if (c.noise.position_mm > 0) o.design.jacobian.position_sigma_mm = c.noise.position_mm;
  if (c.noise.rotation_deg > 0)
    o.design.jacobian.rotation_sigma_rad = c.noise.rotation_deg * 3.14159265358979323846 / 180;
}

}  // namespace

Selection select_batch(const CalibrationConfig& c, const DhChain& nominal,
                       std::optional<Pool>& pool, const SelectionInputs& in, Method method,
                       Eigen::Index batch, Rng& rng) {
  Eigen::VectorXd scale;
  const SelectionSettings& sel = c.selection;
  if (sel.normalize_inputs) scale = (nominal.upper() - nominal.lower()).cwiseInverse();
  if (pool) {
    SelectorOptions so;
    set_common(so, c, method, scale);
    so.threads = c.threads;
    so.diverse_candidates = sel.diverse_candidates;
    so.uncertainty_weight = sel.uncertainty_weight;
    return select_from_pool(so, *pool, in, batch, rng);
  }
  QueryOptions qo;
  set_common(qo, c, method, scale);
  qo.minimizer = sel.query.minimizer;
  qo.direct.mode = sel.query.direct_mode;
  qo.direct.max_evaluations = sel.query.seconds > 0 ? 0 : sel.query.evaluations;
  qo.direct.max_seconds = sel.query.seconds;
  return synthesize_queries(qo, nominal.lower(), nominal.upper(), in, batch, rng);
}

std::vector<IterationRecord> run_calibration(const CalibrationConfig& c, const DhChain& nominal,
                                             const TrueRobot& truth,
                                             const CalibrationCallback& progress) {
  validate(c);
  if (nominal.dof() != truth.chain().dof())
    throw ConfigError("the true robot has " + std::to_string(truth.chain().dof()) +
                      " joints, the nominal robot " + std::to_string(nominal.dof()));
  if (c.preset.network.sizes.front() != nominal.dof() || c.preset.network.sizes.back() != 7)
    throw ConfigError("preset network sizes do not match the robot: input must be " +
                      std::to_string(nominal.dof()) + " and output 7");
  std::vector<IterationRecord> out;
  const ScheduleSettings& schedule = c.schedule;
  const int iterations = iteration_count(schedule);
  for (int rep = 0; rep < schedule.repetitions; ++rep) {
    const Rng root(schedule.seed + std::uint64_t(rep));
    auto stream = [&](Stream s) { return root.fork(s); };
    auto report = [&](int it, int epoch, int epochs, const char* stage) {
      if (progress) progress({rep, schedule.repetitions, it, iterations, epoch, epochs, stage});
    };

    // The model kind's strategy; standardizers from random samples of the nominal robot
    // (thesis §4.2.2), pretraining on the nominal robot (thesis §4.2.3).
    Rng rs = stream(kStandardizer);
    const Eigen::MatrixXd Qs = sample_configurations(nominal, c.preset.standardizer_samples, rs);
    const auto strategy = make_model_strategy({c, nominal, Qs, stream(kInit), stream(kTrain)});
    Rng rp = stream(kPretrain);
    const Eigen::MatrixXd Qp = sample_configurations(nominal, c.preset.pretrain_samples, rp);
    const auto t_pretrain = std::chrono::steady_clock::now();
    strategy->pretrain(Qp, nominal.forward_batch(Qp, c.threads),
                       [&](const EpochInfo& e) { report(0, e.epoch, e.epochs, "pretrain"); });

    // The fixed test set: noise-free poses of the true robot (the error to the real hand).
    Rng rtest = stream(kTest);
    const Eigen::MatrixXd Qtest = sample_configurations(nominal, schedule.test_size, rtest);
    const Eigen::MatrixXd Ytest = truth.poses(Qtest, c.threads);
    auto evaluate = [&](IterationRecord& rec) {
      const auto t0 = std::chrono::steady_clock::now();
      rec.errors = pose_errors(strategy->predict(Qtest), Ytest);
      rec.seconds_eval = seconds_since(t0);
    };
    IterationRecord pre;
    pre.repetition = rep;
    pre.seconds_train = seconds_since(t_pretrain);
    evaluate(pre);
    out.push_back(pre);

    Rng rpool = stream(kPool);
    std::optional<Pool> pool;
    if (c.selection.mode == SelectionMode::Pool)
      pool.emplace(sample_configurations(nominal, c.selection.pool_size, rpool));
    SimulatedLabeler labeler(truth, c.noise, stream(kNoise).key());
    Rng rsel = stream(kSelect);
    MeasuredSet measured(nominal.dof(), c.stopping);
    std::vector<double> validation_history;

    for (int it = 1; it <= iterations; ++it) {
      const Eigen::Index wanted = batch_size(schedule, it);
      const Eigen::Index batch =
          c.stopping.max_poses > 0
              ? std::min<Eigen::Index>(wanted, c.stopping.max_poses - measured.count())
              : wanted;
      IterationRecord rec;
      rec.repetition = rep;
      rec.iteration = it;
      report(it, 0, 0, "select");
      auto t0 = std::chrono::steady_clock::now();
      const Eigen::MatrixXd& TQ = measured.train_q();
      const Eigen::MatrixXd& TY = measured.train_y();
      const SelectionInputs in{TQ.cols() ? &TQ : nullptr, TY.cols() ? &TY : nullptr,
                               strategy->network(), &labeler, strategy->identified()};
      const Method chosen = c.selection.method;
      const bool mcd = chosen == Method::Mcd || chosen == Method::McdDiverse;
      const Method method = mcd && !strategy->has_uncertainty(TQ.cols()) ? Method::Random : chosen;
      Selection s = select_batch(c, nominal, pool, in, method, batch, rsel);
      if (s.plan) {
        rec.design_regime = to_string(s.plan->regime);
        rec.lack_of_fit_position = s.plan->fit.position;
        rec.lack_of_fit_rotation = s.plan->fit.rotation;
      }
      const Eigen::VectorXd last = measured.last();
      if (c.selection.route_batches)
        s = along_short_route(std::move(s), last.size() ? &last : nullptr);
      rec.travel_deg =
          joint_travel(s.Q, {}, last.size() ? &last : nullptr) * 180.0 / 3.14159265358979323846;
      rec.seconds_select = seconds_since(t0);

      report(it, 0, 0, "label");
      t0 = std::chrono::steady_clock::now();
      label_selection(s, labeler);
      rec.seconds_label = seconds_since(t0);
      measured.add(s.Q, s.Y);
      rec.n_train = TQ.cols();

      // Fit to the whole training set (thesis §4.5).
      t0 = std::chrono::steady_clock::now();
      strategy->fit(TQ, TY, it,
                    [&](const EpochInfo& e) { report(it, e.epoch, e.epochs, "train"); });
      rec.seconds_train = seconds_since(t0);
      report(it, 0, 0, "eval");
      evaluate(rec);
      strategy->annotate(rec, TQ, Qtest);
      if (measured.held_out_q().cols() > 0) {
        rec.validation_mm =
            pose_errors(strategy->predict(measured.held_out_q()), measured.held_out_y())
                .position_mm;
        validation_history.push_back(rec.validation_mm);
      }
      if (c.stopping.uncertainty_below > 0) {
        const Model& model =
            *strategy->network();  // validate: model kind dh has no uncertainty rule
        const Eigen::MatrixXd& U =
            pool ? pool->candidates() : Qtest;  // query mode: the test configurations
        McDropoutOptions mo{c.preset.mc_passes,
                            counter_hash(schedule.seed, std::uint64_t(rep), std::uint64_t(it), 7),
                            c.threads};
        rec.uncertainty =
            double(mc_dropout_uncertainty(model.net, model.standardize_inputs(U), mo).mean());
      }
      rec.stopped_by =
          stopping_rule(c.stopping, measured.count(), validation_history, rec.uncertainty);
      out.push_back(rec);
      if (!rec.stopped_by.empty()) break;
    }
  }
  return out;
}

std::vector<IterationSummary> summarize(const std::vector<IterationRecord>& records) {
  std::map<int, std::vector<const IterationRecord*>> by_iteration;
  for (const auto& r : records) by_iteration[r.iteration].push_back(&r);
  std::vector<IterationSummary> out;
  for (const auto& entry : by_iteration) {
    const auto& rs = entry.second;  // a plain reference: clang 14 cannot capture bindings
    IterationSummary s;
    s.iteration = entry.first;
    s.n_train = rs.front()->n_train;
    s.repetitions = int(rs.size());
    const double n = double(rs.size());
    auto stat = [&](auto get, double& mean, double& sem) {
      double m = 0;
      for (auto* r : rs) m += get(*r);
      m /= n;
      double ss = 0;
      for (auto* r : rs) ss += (get(*r) - m) * (get(*r) - m);
      mean = m;
      sem = rs.size() > 1 ? std::sqrt(ss / (n - 1) / n) : 0.0;
    };
    stat([](const IterationRecord& r) { return r.errors.position_mm; }, s.mean.position_mm,
         s.sem.position_mm);
    stat([](const IterationRecord& r) { return r.errors.angular_rad; }, s.mean.angular_rad,
         s.sem.angular_rad);
    stat([](const IterationRecord& r) { return r.errors.geodesic_deg; }, s.mean.geodesic_deg,
         s.sem.geodesic_deg);
    double unused;
    stat([](const IterationRecord& r) { return r.travel_deg; }, s.travel_deg, unused);
    stat(
        [](const IterationRecord& r) {
          return r.seconds_select + r.seconds_label + r.seconds_train + r.seconds_eval;
        },
        s.seconds_total, unused);
    out.push_back(s);
  }
  return out;
}

}  // namespace alcal
