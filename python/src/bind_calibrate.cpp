// alcal._calibrate: `alcal calibrate` with settings from a dict; alcal.calibrate (in
// __init__.py) wraps it and turns the columns into a pandas DataFrame when pandas is there.
#include <filesystem>
#include <map>
#include <optional>
#include <set>

#include "alcal/calib/calibration.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/robot_file.hpp"
#include "bindings.hpp"
#include "convert.hpp"

namespace alcal::python {

using namespace pybind11::literals;

namespace {

// The settings, named as the CLI's options without the dashes (--pool-size: pool_size).
const std::set<std::string>& setting_names() {
  static const std::set<std::string> names = {"preset",
                                              "method",
                                              "mode",
                                              "batch",
                                              "iterations",
                                              "pool_size",
                                              "reps",
                                              "seed",
                                              "robot",
                                              "true_robot",
                                              "base",
                                              "tip",
                                              "noise_pos",
                                              "noise_rot",
                                              "scenario",
                                              "model_kind",
                                              "hybrid_base",
                                              "pose_counts",
                                              "evals",
                                              "seconds",
                                              "optimizer",
                                              "normalize",
                                              "route",
                                              "diverse_m",
                                              "uncertainty_weight",
                                              "movement_penalty",
                                              "max_poses",
                                              "target_mm",
                                              "plateau",
                                              "plateau_batches",
                                              "uncertainty_below",
                                              "pretrain_samples",
                                              "pretrain_epochs",
                                              "train_epochs",
                                              "replay_ratio",
                                              "train_steps",
                                              "threads"};
  return names;
}

std::string valid_list() {
  std::string s;
  for (const auto& n : setting_names()) s += (s.empty() ? "" : ", ") + n;
  return s;
}

class Settings {
 public:
  explicit Settings(const py::dict& d) {
    for (auto item : d) {
      const std::string key =
          setting_cast<std::string>(item.first, "calibrate setting name", "a string");
      if (!setting_names().count(key))
        throw py::value_error("calibrate: unknown setting '" + key + "' (valid: " + valid_list() +
                              ")");
      values_[key] = py::reinterpret_borrow<py::object>(item.second);
    }
  }
  bool has(const std::string& key) const {
    return values_.count(key) && !values_.at(key).is_none();
  }
  py::object get(const std::string& key) const { return values_.at(key); }
  template <class T>
  T value(const std::string& key, T fallback, const char* expected) const {
    return has(key) ? setting_cast<T>(values_.at(key), key, expected) : fallback;
  }
  // A non-negative number, as the CLI's NonNegativeNumber check.
  double non_negative(const std::string& key, double fallback = 0) const {
    const double v = value<double>(key, fallback, "a number");
    if (!(v >= 0))
      throw py::value_error(key + ": must be a non-negative number, got " + std::to_string(v));
    return v;
  }

 private:
  std::map<std::string, py::object> values_;
};

// A robot file path with the URDF chain the settings base and tip choose (as --base, --tip).
DhChain robot_file_setting(const Settings& s, const std::string& path) {
  const auto link = [&](const char* key) {
    return s.has(key) ? std::optional(s.value<std::string>(key, "", "a link name")) : std::nullopt;
  };
  return robot_from_file(path, link("base"), link("tip"));
}

DhChain robot_setting(const Settings& s, const std::string& key) {
  const py::object v = s.get(key);
  if (py::isinstance<py::str>(v)) return robot_file_setting(s, v.cast<std::string>());
  return setting_cast<DhChain>(v, key, "a Robot or a robot file path");
}

py::dict calibrate(const py::dict& settings, py::object progress) {
  const Settings s(settings);
  const std::string preset = s.value<std::string>("preset", "default", "a preset name");
  const std::string method = s.value<std::string>("method", "gsx", "a method name");
  const std::string mode = s.value<std::string>("mode", "pool", "'pool' or 'query'");
  const std::string model_kind =
      s.value<std::string>("model_kind", "mlp", "'mlp', 'hybrid' or 'dh'");
  const std::string hybrid_base =
      s.value<std::string>("hybrid_base", "identified", "'identified' or 'nominal'");

  CalibrationConfig cfg;
  cfg.preset = preset_by_name(preset);
  PresetOverrides o;
  o.pretrain_samples = s.value<int>("pretrain_samples", -1, "an integer");
  o.pretrain_epochs = s.value<int>("pretrain_epochs", -1, "an integer");
  o.train_epochs = s.value<int>("train_epochs", -1, "an integer");
  o.replay_ratio = s.has("replay_ratio") ? s.non_negative("replay_ratio") : -1;
  o.train_steps = s.value<long>("train_steps", -1, "an integer");
  if (s.has("pretrain_samples") && o.pretrain_samples < 1)
    throw py::value_error("pretrain_samples: must be >= 1");
  if (s.has("pretrain_epochs") && o.pretrain_epochs < 0)
    throw py::value_error("pretrain_epochs: must be >= 0");
  if (s.has("train_epochs") && o.train_epochs < 0)
    throw py::value_error("train_epochs: must be >= 0");
  if (s.has("train_steps") && o.train_steps < 1) throw py::value_error("train_steps: must be >= 1");
  apply(o, cfg.preset);
  cfg.method = method_from_string(method);
  cfg.model_kind = model_kind_from_string(model_kind);
  if (hybrid_base != "identified" && hybrid_base != "nominal")
    throw ConfigError("hybrid_base: unknown value '" + hybrid_base +
                      "' (valid: identified, nominal)");
  cfg.hybrid_on_nominal = hybrid_base == "nominal";
  for (long c : s.value<std::vector<long>>("pose_counts", {}, "a list of integers"))
    cfg.pose_counts.push_back(c);
  if (mode != "pool" && mode != "query")
    throw ConfigError("mode: unknown value '" + mode + "' (valid: pool, query)");
  cfg.query_mode = mode == "query";
  const long batch = s.value<long>("batch", 250, "an integer"),
             pool = s.value<long>("pool_size", 20000, "an integer");
  cfg.batch = batch;
  cfg.iterations = s.value<int>("iterations", 5, "an integer");
  cfg.pool_size = pool;
  cfg.repetitions = s.value<int>("reps", 1, "an integer");
  cfg.seed = s.value<std::uint64_t>("seed", 1, "a non-negative integer");
  cfg.query_evaluations = s.value<long>("evals", 2000, "an integer");
  cfg.query_seconds = s.value<double>("seconds", 0, "a number");
  if (cfg.query_seconds < 0) throw py::value_error("seconds: must be a positive number");
  cfg.minimizer = minimizer_by_name(
      s.value<std::string>("optimizer", "direct", "an optimizer name"), cfg.direct_mode);
  cfg.normalize_inputs = s.value<bool>("normalize", false, "a bool");
  cfg.route_batches = s.value<bool>("route", false, "a bool");
  cfg.stopping.max_poses = s.value<long>("max_poses", 0, "an integer");
  if (cfg.stopping.max_poses < 0) throw py::value_error("max_poses: must be >= 0");
  cfg.stopping.target_mm = s.non_negative("target_mm");
  cfg.stopping.plateau_percent = s.non_negative("plateau");
  cfg.stopping.plateau_batches = s.value<int>("plateau_batches", 0, "an integer");
  if (cfg.stopping.plateau_batches < 0) throw py::value_error("plateau_batches: must be >= 0");
  cfg.stopping.uncertainty_below = s.non_negative("uncertainty_below");
  cfg.diverse_candidates = s.value<long>("diverse_m", 0, "an integer");
  if (cfg.diverse_candidates < 0) throw py::value_error("diverse_m: must be >= 0");
  cfg.uncertainty_weight = s.non_negative("uncertainty_weight", 1.0);
  cfg.movement_penalty = s.non_negative("movement_penalty");
  try {
    cfg.design.features =
        feature_map_from_string(s.value<std::string>("features", "auto", "'auto' or 'jacobian'"));
  } catch (const ConfigError& e) {
    throw ConfigError(std::string("features: ") + e.what());
  }
  cfg.design.ridge = s.value<double>("ridge", 1e-3, "a number");
  cfg.design.bait_targets = s.value<long>("bait_targets", 2000, "an integer");
  cfg.noise = {s.non_negative("noise_pos"), s.non_negative("noise_rot")};
  cfg.threads = s.value<int>("threads", 1, "an integer");
  if (cfg.threads < 1 || cfg.threads > 256) throw py::value_error("threads: must be in [1, 256]");

  std::optional<ScenarioHandle> scenario;
  if (s.has("scenario")) {
    for (const char* k : {"robot", "true_robot", "base", "tip", "noise_pos", "noise_rot"})
      if (s.has(k))
        throw py::value_error(std::string("scenario excludes ") + k + " (the scenario names them)");
    const py::object v = s.get("scenario");
    if (py::isinstance<py::str>(v)) {
      const std::string path = v.cast<std::string>();
      scenario = ScenarioHandle{load_scenario(path), std::filesystem::path(path).stem().string()};
    } else {
      scenario = setting_cast<ScenarioHandle>(v, "scenario", "a Scenario or a scenario file path");
    }
    cfg.noise = scenario->scenario.noise;
  }
  try {
    validate(cfg);
  } catch (const ConfigError& e) {  // name the setting, not the struct field
    const std::string msg = e.what(), field = msg.substr(0, msg.find(' '));
    const std::string key = field == "repetitions"         ? "reps"
                            : field == "query_evaluations" ? "evals"
                                                           : "";
    throw ConfigError(key.empty() ? msg : key + msg.substr(field.size()));
  }
  if ((s.has("base") || s.has("tip")) &&
      !(s.has("robot") && py::isinstance<py::str>(s.get("robot"))))
    throw py::value_error(
        "base and tip choose the chain of a URDF robot; robot is not a .urdf file path");
  const DhChain nominal = scenario         ? scenario->scenario.nominal
                          : s.has("robot") ? robot_setting(s, "robot")
                                           : default_robot();
  std::optional<TrueRobot> truth;
  if (scenario)
    truth = scenario->scenario.true_robot();
  else if (s.has("true_robot")) {
    const py::object v = s.get("true_robot");
    if (py::isinstance<py::str>(v))
      truth = TrueRobot(robot_file_setting(s, v.cast<std::string>()));
    else
      truth = setting_cast<TrueRobot>(v, "true_robot", "a TrueRobot, a Robot or a robot file path");
  } else {
    truth = TrueRobot(nominal);
  }

  const CalibrationCallback on_progress = [&](const CalibrationProgress& p) {
    py::gil_scoped_acquire gil;
    check_python_signals();
    if (!progress.is_none())
      progress(py::dict("repetition"_a = p.repetition, "repetitions"_a = p.repetitions,
                        "iteration"_a = p.iteration, "iterations"_a = p.iterations,
                        "epoch"_a = p.epoch, "epochs"_a = p.epochs,
                        "stage"_a = std::string(p.stage)));
  };
  std::vector<IterationRecord> records;
  {
    py::gil_scoped_release nogil;
    records = run_calibration(cfg, nominal, *truth, on_progress);
  }

  // The columns of the CLI's results file, then those of its timing file.
  const std::size_t n = records.size();
  auto ints = [&](auto field) {
    py::array_t<std::int64_t> a(static_cast<py::ssize_t>(n));
    auto v = a.mutable_unchecked<1>();
    for (std::size_t i = 0; i < n; ++i) v(py::ssize_t(i)) = std::int64_t(field(records[i]));
    return a;
  };
  auto reals = [&](auto field) {
    py::array_t<double> a(static_cast<py::ssize_t>(n));
    auto v = a.mutable_unchecked<1>();
    for (std::size_t i = 0; i < n; ++i) v(py::ssize_t(i)) = field(records[i]);
    return a;
  };
  auto texts = [&](auto field) {
    py::list l;
    for (const auto& r : records) l.append(field(r));
    return l;
  };
  const long key_batch = cfg.pose_counts.empty() ? batch : 0, key_pool = cfg.query_mode ? 0 : pool;
  const std::string key_scenario = scenario ? scenario->stem : "none";
  py::dict out;
  out["method"] = texts([&](const IterationRecord&) { return method; });
  out["mode"] = texts([&](const IterationRecord&) { return mode; });
  out["batch"] = ints([&](const IterationRecord&) { return key_batch; });
  out["pool"] = ints([&](const IterationRecord&) { return key_pool; });
  out["rep"] = ints([](const IterationRecord& r) { return r.repetition; });
  out["iteration"] = ints([](const IterationRecord& r) { return r.iteration; });
  out["n_train"] = ints([](const IterationRecord& r) { return r.n_train; });
  out["position_mm"] = reals([](const IterationRecord& r) { return r.errors.position_mm; });
  out["angular_rad"] = reals([](const IterationRecord& r) { return r.errors.angular_rad; });
  out["geodesic_deg"] = reals([](const IterationRecord& r) { return r.errors.geodesic_deg; });
  out["travel_deg"] = reals([](const IterationRecord& r) { return r.travel_deg; });
  out["validation_mm"] = reals([](const IterationRecord& r) { return r.validation_mm; });
  out["uncertainty"] = reals([](const IterationRecord& r) { return r.uncertainty; });
  out["stopped_by"] = texts([](const IterationRecord& r) { return r.stopped_by; });
  out["scenario"] = texts([&](const IterationRecord&) { return key_scenario; });
  out["model"] = texts([&](const IterationRecord&) { return model_kind; });
  out["predicted_mm"] = reals([](const IterationRecord& r) { return r.predicted_mm; });
  out["predicted_rms_mm"] = reals([](const IterationRecord& r) { return r.predicted_rms_mm; });
  out["select_s"] = reals([](const IterationRecord& r) { return r.seconds_select; });
  out["label_s"] = reals([](const IterationRecord& r) { return r.seconds_label; });
  out["train_s"] = reals([](const IterationRecord& r) { return r.seconds_train; });
  out["eval_s"] = reals([](const IterationRecord& r) { return r.seconds_eval; });
  return out;
}

}  // namespace

void bind_calibrate(py::module_& m) {
  m.def("_calibrate", &calibrate, "settings"_a, "progress"_a = py::none(),
        "The engine's calibration loop; use alcal.calibrate.");
}

}  // namespace alcal::python
