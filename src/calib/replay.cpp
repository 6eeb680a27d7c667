#include "alcal/calib/replay.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>

#include "alcal/calib/model_strategy.hpp"
#include "alcal/core/error.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/measure/flange_labels.hpp"
#include "alcal/measure/simulated_cell.hpp"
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
enum ReplayStream : std::uint64_t {
  kReplaySplit = 11,
  kReplaySelect,
  kReplayInit,
  kReplayTrain,
  kCellPool,
  kCellTest,
  kCellNoise
};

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

// Where a loop on target rows gets its candidates, its measurements and its test rows.
class RowSource {
 public:
  virtual ~RowSource() = default;
  virtual const Eigen::MatrixXd& candidates() const = 0;  // dof × N
  // The rows of candidates `picks` (columns of candidates()), measured in that order.
  virtual MeasurementSet measure(const std::vector<Eigen::Index>& picks) = 0;
  virtual const MeasurementSet& test() const = 0;  // the rows a model is scored on
};

// A recorded log split into a test set and a pool: each pick's rows looked up.
class LogSource final : public RowSource {
 public:
  LogSource(const MeasurementSet& log, const ReplaySplit& split)
      : log_(log),
        pool_ids_(split.pool),
        candidates_(configuration_joints(log, split.pool)),
        test_(measurement_configs(log, split.test)) {}
  const Eigen::MatrixXd& candidates() const override { return candidates_; }
  MeasurementSet measure(const std::vector<Eigen::Index>& picks) override {
    std::vector<int> ids;
    for (Eigen::Index i : picks) ids.push_back(pool_ids_[std::size_t(i)]);
    return measurement_configs(log_, ids);
  }
  const MeasurementSet& test() const override { return test_; }

 private:
  const MeasurementSet& log_;
  std::vector<int> pool_ids_;
  Eigen::MatrixXd candidates_;
  MeasurementSet test_;
};

// A simulated cell: the true arm measured live, the candidates a sample of the joint box,
// the test rows noise-free (the error to the real targets).
class CellSource final : public RowSource {
 public:
  CellSource(const CalibrationConfig& c, const SerialChain& nominal, const TrueRobot& truth,
             const SensorCell& cell, const SensorNoise& noise, const Rng& root)
      : truth_(truth), cell_(cell), noise_(noise), rng_(root.fork(kCellNoise)) {
    Rng rpool = root.fork(kCellPool), rtest = root.fork(kCellTest);
    candidates_ = sample_configurations(nominal, c.selection.pool_size, rpool);
    Rng unused(0);
    test_ =
        simulate_measurements(truth, sample_configurations(nominal, c.schedule.test_size, rtest),
                              cell, MeasurementNoise{}, unused);
    test_.source = "the simulated test configurations";
  }
  const Eigen::MatrixXd& candidates() const override { return candidates_; }
  MeasurementSet measure(const std::vector<Eigen::Index>& picks) override {
    Eigen::MatrixXd Q(candidates_.rows(), Eigen::Index(picks.size()));
    for (std::size_t i = 0; i < picks.size(); ++i)
      Q.col(Eigen::Index(i)) = candidates_.col(picks[i]);
    MeasurementSet m = simulate_measurements(truth_, Q, cell_, noise_, rng_);
    for (int& id : m.config) id = int(picks[std::size_t(id)]);  // configuration = candidate
    m.source = "the simulated cell";
    return m;
  }
  const MeasurementSet& test() const override { return test_; }

 private:
  const TrueRobot& truth_;
  const SensorCell& cell_;
  SensorNoise noise_;
  Rng rng_;
  Eigen::MatrixXd candidates_;
  MeasurementSet test_;
};

// What a repetition on target rows needs beyond the source.
struct RowLoop {
  const CalibrationConfig& c;  // the design's σ set, noise cleared
  const ReplaySettings& settings;
  const SerialChain& nominal;
  const SensorCell& start_cell;   // identification's start (and the design's before a fit)
  const MeasurementDesign& like;  // targets, station, σ
};

}  // namespace

void validate_row_loop(const CalibrationConfig& config) {
  validate_member("schedule", [&] { validate(config.schedule); });
  validate_selection(config);
  const Method method = config.selection.method;
  const bool hybrid = config.model.kind == ModelKind::Hybrid;
  if (config.model.kind == ModelKind::Mlp)
    throw FieldError("model.kind",
                     " = mlp; a loop on target rows needs a kinematic model through the cell: "
                     "dh, or hybrid (a correction network over it)");
  if (method == Method::Igs)
    throw FieldError(
        "selection.method",
        " = igs; igs labels each pick while selecting, which a loop on target rows cannot: "
        "use " +
            method_names_where([](const MethodInfo& i) { return i.method != Method::Igs; }));
  if (method_info(method).needs_network && !hybrid)
    throw FieldError("selection.method",
                     " = " + to_string(method) + "; model kind dh has no network: use " +
                         method_names_where([](const MethodInfo& i) { return !i.needs_network; }) +
                         " (or model kind hybrid)");
  if (hybrid && config.model.identification.joint_errors.any())
    throw FieldError(std::string("model.identification.joint_errors.") +
                         asking_field(config.model.identification.joint_errors),
                     " is set; a hybrid on target rows corrects the nominal arm, which holds no "
                     "joint errors: identify them with model kind dh");
  if (config.selection.mode != SelectionMode::Pool)
    throw FieldError("selection.mode",
                     " = query; a loop on target rows picks from candidates: pool mode");
  if (config.stopping.any())
    throw FieldError(config.stopping.max_poses > 0           ? "stopping.max_poses"
                     : config.stopping.uncertainty_below > 0 ? "stopping.uncertainty_below"
                     : config.stopping.target_mm > 0         ? "stopping.target_mm"
                                                             : "stopping.plateau_batches",
                     " is set; a loop on target rows has no stopping rules yet: its schedule "
                     "is the pose counts");
}

namespace {

// One repetition: batches picked from the source, the arm and the cell identified (and a
// hybrid's network trained) after each, scored on the source's test rows.
void run_repetition(const RowLoop& loop, RowSource& source, int rep, const Rng& root,
                    const ReplayCallback& progress, std::vector<ReplayRecord>& out) {
  const CalibrationConfig& c = loop.c;
  const ScheduleSettings& schedule = c.schedule;
  const int iterations = iteration_count(schedule);
  const Method method = c.selection.method;
  const bool hybrid = c.model.kind == ModelKind::Hybrid;
  validate_member("schedule", [&] { validate_fits_pool(schedule, source.candidates().cols()); });
  const MeasurementSet& test = source.test();
  std::optional<Pool> pool;
  pool.emplace(source.candidates());
  Rng rsel = root.fork(kReplaySelect);
  const Rng rinit = root.fork(kReplayInit);
  Rng rtrain = root.fork(kReplayTrain);
  std::optional<Model> model;  // hybrid: the correction network of the last batch
  Eigen::MatrixXd picked_q(loop.nominal.dof(), 0);
  MeasurementSet measured;
  measured.kind = loop.like.kind;
  std::optional<CellIdentificationResult> fit;
  for (int it = 1; it <= iterations; ++it) {
    if (progress) progress({rep, schedule.repetitions, it, iterations});
    ReplayRecord rec;
    rec.repetition = rep;
    rec.iteration = it;
    auto t0 = std::chrono::steady_clock::now();
    MeasurementDesign design = loop.like;
    design.chain = fit ? &fit->chain : &loop.nominal;
    design.cell = fit ? &fit->cell : &loop.start_cell;
    design.measured = &measured;
    if (fit) design.unexplained_mm = fit->residual_scale_mm;
    SelectionInputs in;
    in.labeled_Q = &picked_q;
    in.measurements = &design;
    if (model) in.model = &*model;
    // The network's methods pick at random until there is a network to ask.
    const Method now = method_info(method).needs_network && !model ? Method::Random : method;
    const Selection s =
        select_batch(c, loop.nominal, pool, in, now, batch_size(schedule, it), rsel);
    if (s.plan) {
      rec.design_regime = to_string(s.plan->regime);
      rec.lack_of_fit = s.plan->fit.position;
    }
    rec.seconds_select = elapsed_seconds(t0);
    const Eigen::Index before = picked_q.cols();
    picked_q.conservativeResize(Eigen::NoChange, before + Eigen::Index(s.indices.size()));
    for (std::size_t j = 0; j < s.indices.size(); ++j)
      picked_q.col(before + Eigen::Index(j)) = source.candidates().col(s.indices[j]);
    append_rows(measured, source.measure(s.indices));

    t0 = std::chrono::steady_clock::now();
    CellIdentificationOptions id = loop.settings.identification;
    id.hold_kinematics = !c.model.identifies_dh();  // a hybrid on the nominal arm
    id.joint_errors = c.model.identification.joint_errors;
    try {
      fit.emplace(identify_with_cell(loop.nominal, measured, loop.start_cell, id));
    } catch (const ConfigError& e) {
      throw ConfigError("repetition " + std::to_string(rep) + ", after " +
                        std::to_string(picked_q.cols()) + " configurations: " + e.what());
    }
    rec.poses = picked_q.cols();
    rec.rows = measured.size();
    rec.rejected = Eigen::Index(fit->rejected.size());
    rec.rank = fit->observability.rank;
    rec.parameters = fit->observability.parameters;
    Eigen::MatrixXd tips;
    if (hybrid) {
      model = train_hybrid(c, *fit, measured, source.candidates(), rinit.fork(std::uint64_t(it)),
                           rtrain);
      tips = model->predict_poses(test.Q, c.threads);
    } else {
      tips = fit->chain.forward_batch(test.Q, c.threads);
    }
    rec.seconds_fit = elapsed_seconds(t0);
    rec.test = summarize_target_errors(target_errors(tips, test, fit->cell), test).back();
    out.push_back(rec);
  }
}

// c with the design's σ those of `like` and the labels' noise cleared (the rows carry it).
CalibrationConfig design_config(const CalibrationConfig& config, const MeasurementDesign& like) {
  CalibrationConfig c = config;
  c.noise = {};
  c.selection.design.jacobian.position_sigma_mm = like.position_sigma_mm;
  c.selection.design.jacobian.rotation_sigma_rad = like.rotation_sigma_rad;
  return c;
}

}  // namespace

std::vector<ReplayRecord> run_replay(const CalibrationConfig& config,
                                     const ReplaySettings& settings, const SerialChain& nominal,
                                     const MeasurementSet& m, const SensorCell& given_cell,
                                     const ReplayCallback& progress) {
  validate_member("replay", [&] { settings.validate(); });
  validate_row_loop(config);
  if (m.dof() != nominal.dof())
    throw ConfigError(m.source + ": " + std::to_string(m.dof()) + " joint columns, the robot has " +
                      std::to_string(nominal.dof()) + " joints");
  const SensorCell start_cell = complete_cell(given_cell, m, "the cell");
  // The design linearizes with the log's own noise where it states one.
  // Where the log states no σ: the noise of the settings, else the design's default.
  const JacobianFeatureOptions& jf = config.selection.design.jacobian;
  const double position_sigma =
      config.noise.position_mm > 0 ? config.noise.position_mm : jf.position_sigma_mm;
  const double rotation_sigma = config.noise.rotation_deg > 0
                                    ? config.noise.rotation_deg * 3.14159265358979323846 / 180
                                    : jf.rotation_sigma_rad;
  MeasurementDesign like = design_like(m, position_sigma, rotation_sigma);
  like.include_fixed_links = settings.identification.include_fixed_links;
  like.still_joint_deg = settings.identification.still_joint_deg;
  const CalibrationConfig c = design_config(config, like);
  const RowLoop loop{c, settings, nominal, start_cell, like};
  std::vector<ReplayRecord> out;
  for (int rep = 0; rep < c.schedule.repetitions; ++rep) {
    LogSource source(m, replay_split(m, settings.test_fraction, c.schedule.seed, rep));
    run_repetition(loop, source, rep, Rng(c.schedule.seed + std::uint64_t(rep)), progress, out);
  }
  return out;
}

std::vector<ReplayRecord> run_simulated_cell(const CalibrationConfig& config,
                                             const ReplaySettings& settings,
                                             const SerialChain& nominal, const TrueRobot& truth,
                                             const SensorCell& true_cell, const SensorNoise& noise,
                                             const ReplayCallback& progress) {
  validate_member("replay", [&] { settings.validate(); });
  validate_row_loop(config);
  noise.validate();
  if (truth.chain().dof() != nominal.dof())
    throw ConfigError("the true robot has " + std::to_string(truth.chain().dof()) +
                      " joints, the nominal robot " + std::to_string(nominal.dof()));
  std::vector<ReplayRecord> out;
  for (int rep = 0; rep < config.schedule.repetitions; ++rep) {
    // What the sensor's rows will look like (their σ), from a few configurations of the
    // repetition's own seed: repetition r is the run of seed + r alone.
    Rng preview_rng(config.schedule.seed + std::uint64_t(rep));
    const MeasurementSet preview = simulate_measurements(
        truth, sample_configurations(nominal, 16, preview_rng), true_cell, noise, preview_rng);
    if (preview.size() == 0) throw ConfigError("the simulated cell loses every row");
    const JacobianFeatureOptions& jf = config.selection.design.jacobian;
    MeasurementDesign like = design_like(preview, jf.position_sigma_mm, jf.rotation_sigma_rad);
    like.targets.clear();
    for (const Target& t : true_cell.targets) like.targets.push_back(t.id);
    like.include_fixed_links = settings.identification.include_fixed_links;
    like.still_joint_deg = settings.identification.still_joint_deg;
    // Identification knows nothing of the true cell: every block unknown, at the identity;
    // it knows the tracker's data sheet, its beam noise.
    SensorCell start_cell = complete_cell({}, preview, "the cell");
    for (SensorStation& st : start_cell.stations)
      st.noise = {noise.along_mm, noise.along_mm_per_m, noise.across_mm_per_m};
    const CalibrationConfig c = design_config(config, like);
    const RowLoop loop{c, settings, nominal, start_cell, like};
    const Rng root(c.schedule.seed + std::uint64_t(rep));
    CellSource source(c, nominal, truth, true_cell, noise, root);
    run_repetition(loop, source, rep, root, progress, out);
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

IterationRecord iteration_record(const ReplayRecord& r) {
  IterationRecord out;
  out.repetition = r.repetition;
  out.iteration = r.iteration;
  out.n_train = r.poses;
  out.errors.position_mm = r.test.mean_mm;
  out.errors.geodesic_deg = r.test.mean_deg;
  out.errors.angular_rad = r.test.mean_deg * 3.14159265358979323846 / 360;  // half the angle
  out.travel_deg = std::numeric_limits<double>::quiet_NaN();
  out.seconds_select = r.seconds_select;
  out.seconds_train = r.seconds_fit;
  out.design_regime = r.design_regime;
  out.lack_of_fit_position = r.lack_of_fit;
  return out;
}

}  // namespace alcal
