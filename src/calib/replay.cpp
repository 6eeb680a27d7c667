#include "alcal/calib/replay.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>

#include "alcal/calib/model_strategy.hpp"
#include "alcal/core/error.hpp"
#include "alcal/measure/flange_labels.hpp"
#include "alcal/model/model.hpp"
#include "alcal/select/method_registry.hpp"
#include "alcal/select/selector.hpp"

namespace alcal {

void ReplaySettings::validate() const {
  if (!(test_fraction > 0 && test_fraction < 1))
    throw FieldError("test_fraction",
                     " = " + std::to_string(test_fraction) + "; must be in (0, 1)");
  validate_member("identification", [&] { identification.validate(); });
}

ReplaySplit split_configurations(const MeasurementSet& m, double test_fraction, Rng& rng) {
  std::vector<int> ids = configuration_ids(m);
  const auto n = Eigen::Index(ids.size());
  if (n < 2)
    throw ConfigError(m.source + ": " + std::to_string(n) +
                      " configuration(s); a replay needs at least 2 (a test set and a pool)");
  const Eigen::Index test =
      std::clamp<Eigen::Index>(Eigen::Index(std::llround(test_fraction * double(n))), 1, n - 1);
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) order[std::size_t(i)] = i;
  for (Eigen::Index i = 0; i < test; ++i) {  // partial Fisher–Yates
    const auto j = i + Eigen::Index(rng.below(std::uint64_t(n - i)));
    std::swap(order[std::size_t(i)], order[std::size_t(j)]);
  }
  std::vector<std::uint8_t> in_test(static_cast<std::size_t>(n), 0);
  for (Eigen::Index i = 0; i < test; ++i) in_test[std::size_t(order[std::size_t(i)])] = 1;
  ReplaySplit s;
  for (Eigen::Index i = 0; i < n; ++i)
    (in_test[std::size_t(i)] ? s.test : s.pool).push_back(ids[std::size_t(i)]);
  return s;
}

namespace {

// Independent streams of one repetition (the split does not depend on the selector).
enum ReplayStream : std::uint64_t { kReplaySplit = 11, kReplaySelect, kReplayInit, kReplayTrain };

}  // namespace

ReplaySplit replay_split(const MeasurementSet& m, double test_fraction, std::uint64_t seed,
                         int repetition) {
  Rng rng = Rng(seed + std::uint64_t(repetition)).fork(kReplaySplit);
  return split_configurations(m, test_fraction, rng);
}

namespace {

double elapsed_seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A hybrid model over the fit's arm, its correction network trained on the flange poses
// that the kept rows give through the fit's cell (flange_labels.hpp); the input
// standardizer from the pool's configurations (the distribution the arm works in).
Model train_hybrid(const CalibrationConfig& c, const CellIdentificationResult& fit,
                   const MeasurementSet& measured, const Eigen::MatrixXd& Qpool, Rng init,
                   Rng& train) {
  std::vector<std::uint8_t> rejected(std::size_t(measured.size()), 0);
  for (const RejectedRow& r : fit.rejected) rejected[std::size_t(r.row)] = 1;
  std::vector<Eigen::Index> kept;
  for (Eigen::Index r = 0; r < measured.size(); ++r)
    if (!rejected[std::size_t(r)]) kept.push_back(r);
  const FlangeLabels labels = flange_labels(fit.chain, fit.cell, measurement_rows(measured, kept));
  Model model = hybrid_model(c.preset.residual_network, Qpool, fit.chain, init);
  model.output = correction_standardizer(model.network_targets(labels.Q, labels.Y));
  TrainOptions o = c.preset.residual;
  o.threads = c.threads;
  o.epochs = epochs_for_steps(c.preset.residual_steps, long(labels.Q.cols()), o.batch_size);
  Adam<float> adam(model.net.num_params(), c.preset.adam);
  train_correction(model, adam, labels.Q, labels.Y, o, c.preset.residual_holdout, train);
  return model;
}

}  // namespace

std::vector<ReplayRecord> run_replay(const CalibrationConfig& config,
                                     const ReplaySettings& settings, const SerialChain& nominal,
                                     const MeasurementSet& m, const SensorCell& given_cell,
                                     const ReplayCallback& progress) {
  validate_member("replay", [&] { settings.validate(); });
  validate_member("schedule", [&] { validate(config.schedule); });
  validate_selection(config);
  const Method method = config.selection.method;
  const bool hybrid = config.model.kind == ModelKind::Hybrid;
  if (config.model.kind == ModelKind::Mlp)
    throw FieldError("model.kind",
                     " = mlp; a replay of target rows needs a kinematic model through the cell: "
                     "dh, or hybrid (a correction network over it)");
  if (method == Method::Igs)
    throw FieldError(
        "selection.method",
        " = igs; igs labels each pick while selecting, which a recorded log cannot: "
        "use " +
            method_names_where([](const MethodInfo& i) { return i.method != Method::Igs; }));
  if (method_info(method).needs_network && !hybrid)
    throw FieldError("selection.method",
                     " = " + to_string(method) + "; model kind dh has no network: use " +
                         method_names_where([](const MethodInfo& i) { return !i.needs_network; }) +
                         " (or model kind hybrid)");
  if (config.selection.mode != SelectionMode::Pool)
    throw FieldError("selection.mode", " = query; a replay picks from the log: pool mode");
  if (m.dof() != nominal.dof())
    throw ConfigError(m.source + ": " + std::to_string(m.dof()) + " joint columns, the robot has " +
                      std::to_string(nominal.dof()) + " joints");
  const SensorCell start_cell = complete_cell(given_cell, m, "the cell");

  // The design linearizes with the log's own noise where it states one.
  CalibrationConfig c = config;
  c.noise = {};
  JacobianFeatureOptions& jf = c.selection.design.jacobian;
  MeasurementDesign like = design_like(m, jf.position_sigma_mm, jf.rotation_sigma_rad);
  jf.position_sigma_mm = like.position_sigma_mm;
  jf.rotation_sigma_rad = like.rotation_sigma_rad;
  like.include_fixed_links = settings.identification.include_fixed_links;
  like.still_joint_deg = settings.identification.still_joint_deg;

  const ScheduleSettings& schedule = c.schedule;
  const int iterations = iteration_count(schedule);
  std::vector<ReplayRecord> out;
  for (int rep = 0; rep < schedule.repetitions; ++rep) {
    const ReplaySplit split = replay_split(m, settings.test_fraction, schedule.seed, rep);
    validate_member("schedule",
                    [&] { validate_fits_pool(schedule, Eigen::Index(split.pool.size())); });
    const MeasurementSet test = measurement_configs(m, split.test);
    const Eigen::MatrixXd Qpool = configuration_joints(m, split.pool);
    std::optional<Pool> pool;
    pool.emplace(Qpool);
    const Rng root(schedule.seed + std::uint64_t(rep));
    Rng rsel = root.fork(kReplaySelect);
    const Rng rinit = root.fork(kReplayInit);
    Rng rtrain = root.fork(kReplayTrain);
    std::optional<Model> model;  // hybrid: the correction network of the last batch

    std::vector<int> picked;
    Eigen::MatrixXd picked_q(m.dof(), 0);
    MeasurementSet measured;
    measured.kind = m.kind;
    std::optional<CellIdentificationResult> fit;
    for (int it = 1; it <= iterations; ++it) {
      if (progress) progress({rep, schedule.repetitions, it, iterations});
      ReplayRecord rec;
      rec.repetition = rep;
      rec.iteration = it;
      auto t0 = std::chrono::steady_clock::now();
      MeasurementDesign design = like;
      design.chain = fit ? &fit->chain : &nominal;
      design.cell = fit ? &fit->cell : &start_cell;
      design.measured = &measured;
      SelectionInputs in;
      in.labeled_Q = &picked_q;
      in.measurements = &design;
      if (model) in.model = &*model;
      // The network's methods pick at random until there is a network to ask.
      const Method now = method_info(method).needs_network && !model ? Method::Random : method;
      const Selection s = select_batch(c, nominal, pool, in, now, batch_size(schedule, it), rsel);
      if (s.plan) {
        rec.design_regime = to_string(s.plan->regime);
        rec.lack_of_fit = s.plan->fit.position;
      }
      rec.seconds_select = elapsed_seconds(t0);
      const Eigen::Index before = picked_q.cols();
      picked_q.conservativeResize(Eigen::NoChange, before + Eigen::Index(s.indices.size()));
      for (std::size_t j = 0; j < s.indices.size(); ++j) {
        picked.push_back(split.pool[std::size_t(s.indices[j])]);
        picked_q.col(before + Eigen::Index(j)) = Qpool.col(s.indices[j]);
      }
      measured = measurement_configs(m, picked);

      t0 = std::chrono::steady_clock::now();
      CellIdentificationOptions id = settings.identification;
      id.hold_kinematics = !c.model.identifies_dh();  // a hybrid on the nominal arm
      try {
        fit.emplace(identify_with_cell(nominal, measured, start_cell, id));
      } catch (const ConfigError& e) {
        throw ConfigError("replay, repetition " + std::to_string(rep) + ", after " +
                          std::to_string(picked.size()) + " configurations: " + e.what());
      }
      rec.poses = Eigen::Index(picked.size());
      rec.rows = measured.size();
      rec.rejected = Eigen::Index(fit->rejected.size());
      rec.rank = fit->observability.rank;
      rec.parameters = fit->observability.parameters;
      Eigen::MatrixXd tips;
      if (hybrid) {
        model = train_hybrid(c, *fit, measured, Qpool, rinit.fork(std::uint64_t(it)), rtrain);
        tips = model->predict_poses(test.Q, c.threads);
      } else {
        tips = fit->chain.forward_batch(test.Q, c.threads);
      }
      rec.seconds_fit = elapsed_seconds(t0);
      const TargetErrors e = target_errors(tips, test, fit->cell);
      rec.test = summarize_target_errors(e, test).back();
      out.push_back(rec);
    }
  }
  return out;
}

std::vector<ReplaySummary> summarize(const std::vector<ReplayRecord>& records) {
  std::map<int, std::vector<const ReplayRecord*>> by_iteration;
  for (const auto& r : records) by_iteration[r.iteration].push_back(&r);
  std::vector<ReplaySummary> out;
  for (const auto& entry : by_iteration) {
    const auto& rs = entry.second;
    ReplaySummary s;
    s.iteration = entry.first;
    s.poses = rs.front()->poses;
    s.repetitions = int(rs.size());
    const double n = double(rs.size());
    for (auto* r : rs) s.mean_mm += r->test.mean_mm / n;
    double ss = 0;
    for (auto* r : rs) ss += (r->test.mean_mm - s.mean_mm) * (r->test.mean_mm - s.mean_mm);
    s.sem_mm = rs.size() > 1 ? std::sqrt(ss / (n - 1) / n) : 0.0;
    out.push_back(s);
  }
  return out;
}

}  // namespace alcal
