// alcal._calibrate: `alcal calibrate` with settings from a dict; alcal.calibrate (in
// __init__.py) wraps it and turns the columns into a pandas DataFrame when pandas is there.
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <type_traits>
#include <variant>

#include "alcal/calib/calibration.hpp"
#include "alcal/calib/replay.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/measurement_csv.hpp"
#include "alcal/io/results_file.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/io/sensor_cell_file.hpp"
#include "alcal/io/settings_table.hpp"
#include "bindings.hpp"
#include "convert.hpp"

namespace alcal::python {

using namespace pybind11::literals;

namespace {

// The settings table's rows by their Python name: the CLI's flag without the dashes
// (--pool-size: pool_size).
std::string python_name(const SettingRow& row) {
  std::string n = std::string(row.flag).substr(2);
  for (char& ch : n)
    if (ch == '-') ch = '_';
  return n;
}

// The table's settings and those naming robots and scenarios, which Python passes as
// objects or paths.
const std::set<std::string>& setting_names() {
  static const std::set<std::string> names = [] {
    std::set<std::string> n = {"robot",  "true_robot",    "base",         "tip",         "scenario",
                               "replay", "test_fraction", "reject_sigma", "length_unit", "cell"};
    for (const auto& row : settings_table())
      if (*row.flag) n.insert(python_name(row));
    return n;
  }();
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

template <class T>
const char* expected_type() {
  if constexpr (std::is_same_v<T, bool>) return "a bool";
  if constexpr (std::is_same_v<T, std::string>) return "a string";
  if constexpr (std::is_same_v<T, std::vector<long>>) return "a list of integers";
  if constexpr (std::is_same_v<T, std::uint64_t>) return "a non-negative integer";
  if constexpr (std::is_same_v<T, double>) return "a number";
  return "an integer";
}

// The check of a row (the command line's) on a Python value; "" when it passes.
template <class T>
std::string python_check(const SettingCheck& c, const T& v) {
  if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
    if (c.kind == SettingCheck::Kind::AtLeast && c.lo == 0 && std::is_floating_point_v<T>)
      return v >= 0 ? "" : "must be a non-negative number, got " + std::to_string(v);
    // Python has always taken seconds=0 for "no time budget", which the CLI says by
    // leaving --seconds out: only a negative value is refused here.
    if (c.kind == SettingCheck::Kind::Positive) return v >= 0 ? "" : "must be a positive number";
    return check_failure(c, double(v));
  }
  return "";
}

// The given settings over the defaults, through the settings table.
RunSettings run_settings(const Settings& s) {
  RunSettings out;
  for (const auto& row : settings_table()) {
    if (!*row.flag) continue;
    const std::string name = python_name(row);
    if (!s.has(name)) continue;
    std::visit(
        [&](const auto& a) {
          using T = std::decay_t<decltype(a.get(out))>;
          const T v = s.value<T>(name, T{}, expected_type<T>());
          if (const std::string why = python_check(row.cli, v); !why.empty())
            throw py::value_error(name + ": " + why);
          try {
            a.set(out, v);
          } catch (const ConfigError& e) {
            throw ConfigError(name + ": " + e.what());
          }
        },
        row.access);
  }
  return out;
}

}  // namespace

void validate_naming_keywords(const std::function<void()>& check) {
  try {
    check();
  } catch (const FieldError& e) {  // name the setting that sets the field
    const SettingRow* row = setting_by_field(e.field());
    if (!row || !*row->flag) throw;
    throw ConfigError(python_name(*row) + e.detail());
  }
}

namespace {

// One column of a results table: field(record) for every record, as a NumPy array.
template <class Record, class Field>
py::array_t<std::int64_t> int_column(const std::vector<Record>& records, Field field) {
  py::array_t<std::int64_t> a(static_cast<py::ssize_t>(records.size()));
  auto v = a.mutable_unchecked<1>();
  for (std::size_t i = 0; i < records.size(); ++i)
    v(py::ssize_t(i)) = std::int64_t(field(records[i]));
  return a;
}
template <class Record, class Field>
py::array_t<double> real_column(const std::vector<Record>& records, Field field) {
  py::array_t<double> a(static_cast<py::ssize_t>(records.size()));
  auto v = a.mutable_unchecked<1>();
  for (std::size_t i = 0; i < records.size(); ++i) v(py::ssize_t(i)) = field(records[i]);
  return a;
}

// The loop on target rows (calib/replay.hpp) as columns: those of `calibrate --replay`'s
// results file, then its timing file's.
py::dict row_loop_columns(const std::vector<ReplayRecord>& records, const CalibrationConfig& cfg) {
  auto ints = [&](auto field) { return int_column(records, field); };
  auto reals = [&](auto field) { return real_column(records, field); };
  py::list method, model, regime;
  for (const auto& r : records) {
    method.append(to_string(cfg.selection.method));
    model.append(to_string(cfg.model.kind));
    regime.append(r.design_regime);
  }
  py::dict out;
  out["method"] = method;
  out["model"] = model;
  out["rep"] = ints([](const ReplayRecord& r) { return r.repetition; });
  out["iteration"] = ints([](const ReplayRecord& r) { return r.iteration; });
  out["poses"] = ints([](const ReplayRecord& r) { return r.poses; });
  out["rows"] = ints([](const ReplayRecord& r) { return r.rows; });
  out["rejected"] = ints([](const ReplayRecord& r) { return r.rejected; });
  out["rank"] = ints([](const ReplayRecord& r) { return r.rank; });
  out["parameters"] = ints([](const ReplayRecord& r) { return r.parameters; });
  out["test_rows"] = ints([](const ReplayRecord& r) { return r.test.n; });
  out["mean_mm"] = reals([](const ReplayRecord& r) { return r.test.mean_mm; });
  out["rms_mm"] = reals([](const ReplayRecord& r) { return r.test.rms_mm; });
  out["p95_mm"] = reals([](const ReplayRecord& r) { return r.test.p95_mm; });
  out["max_mm"] = reals([](const ReplayRecord& r) { return r.test.max_mm; });
  out["mean_deg"] = reals([](const ReplayRecord& r) { return r.test.mean_deg; });
  out["p95_deg"] = reals([](const ReplayRecord& r) { return r.test.p95_deg; });
  out["max_deg"] = reals([](const ReplayRecord& r) { return r.test.max_deg; });
  out["regime"] = regime;
  out["lack_of_fit"] = reals([](const ReplayRecord& r) { return r.lack_of_fit; });
  out["select_s"] = reals([](const ReplayRecord& r) { return r.seconds_select; });
  out["fit_s"] = reals([](const ReplayRecord& r) { return r.seconds_fit; });
  return out;
}

// calibrate(replay=...) or a scenario with a cell: the loop on target rows.
py::dict calibrate_on_rows(const Settings& s, CalibrationConfig cfg,
                           const std::optional<ScenarioHandle>& scenario, py::object progress) {
  if (!s.has("model_kind")) cfg.model.kind = ModelKind::Dh;  // the arm through the cell
  ReplaySettings settings;
  settings.test_fraction = s.value<double>("test_fraction", settings.test_fraction, "a number");
  settings.identification.reject_sigma =
      s.value<double>("reject_sigma", settings.identification.reject_sigma, "a number");
  const ReplayCallback on_progress = [&](const ReplayProgress& p) {
    py::gil_scoped_acquire gil;
    check_python_signals();
    if (!progress.is_none())
      progress(py::dict("repetition"_a = p.repetition, "repetitions"_a = p.repetitions,
                        "iteration"_a = p.iteration, "iterations"_a = p.iterations, "epoch"_a = 0,
                        "epochs"_a = 0, "stage"_a = std::string("fit")));
  };
  std::vector<ReplayRecord> records;
  if (scenario) {
    for (const char* k : {"replay", "cell", "test_fraction", "length_unit"})
      if (s.has(k))
        throw py::value_error(std::string(k) + " is a setting of replay, not of a scenario's cell");
    const TrueRobot truth = scenario->scenario.true_robot();
    {
      py::gil_scoped_release nogil;
      validate_naming_keywords([&] {
        records =
            run_simulated_cell(cfg, settings, scenario->scenario.nominal, truth,
                               *scenario->scenario.cell, scenario->scenario.sensor, on_progress);
      });
    }
    return row_loop_columns(records, cfg);
  }
  for (const char* k : {"true_robot", "noise_pos", "noise_rot"})
    if (s.has(k))
      throw py::value_error(std::string("replay excludes ") + k + " (the log is the truth)");
  const py::object robot = s.has("robot") ? s.get("robot") : py::cast(default_robot());
  const std::optional<std::string> base =
      s.has("base") ? std::optional(s.value<std::string>("base", "", "a string")) : std::nullopt;
  const std::optional<std::string> tip =
      s.has("tip") ? std::optional(s.value<std::string>("tip", "", "a string")) : std::nullopt;
  const RobotSource source =
      py::isinstance<py::str>(robot)
          ? robot_from_source(robot.cast<std::string>(), base, tip)
          : RobotSource{setting_cast<DhChain>(robot, "robot", "a Robot or a robot file path"),
                        std::nullopt};
  const MeasurementSet log =
      read_measurements(s.value<std::string>("replay", "", "a measurement CSV's path"),
                        {.dof = source.chain.dof(),
                         .joint_names = joint_names(source),
                         .length_scale = length_unit_scale(
                             s.value<std::string>("length_unit", "mm", "a string"))})
          .set;
  SensorCell cell;
  if (s.has("cell")) {
    const py::object v = s.get("cell");
    cell = py::isinstance<py::str>(v)
               ? load_sensor_cell(v.cast<std::string>())
               : setting_cast<SensorCell>(v, "cell", "a Cell or a cell file path");
  }
  settings.identification.link_names = link_names(source);
  {
    py::gil_scoped_release nogil;
    validate_naming_keywords(
        [&] { records = run_replay(cfg, settings, source.chain, log, cell, on_progress); });
  }
  return row_loop_columns(records, cfg);
}

py::dict calibrate(const py::dict& settings, py::object progress) {
  const Settings s(settings);
  const RunSettings run = run_settings(s);
  CalibrationConfig cfg = calibration_config(run);
  cfg.selection.query.minimizer = minimizer_by_name(run.optimizer, cfg.selection.query.direct_mode);
  if (s.has("replay")) {
    if (s.has("scenario")) throw py::value_error("replay excludes scenario (the log is the truth)");
    return calibrate_on_rows(s, cfg, std::nullopt, progress);
  }
  for (const char* k : {"cell", "test_fraction", "length_unit"})
    if (s.has(k)) throw py::value_error(std::string(k) + " is a setting of replay");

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
    if (scenario->scenario.cell) return calibrate_on_rows(s, cfg, scenario, progress);
  }
  if (s.has("reject_sigma"))
    throw py::value_error("reject_sigma is a setting of replay and of a scenario with a cell");
  validate_naming_keywords([&] { validate(cfg); });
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
  auto ints = [&](auto field) { return int_column(records, field); };
  auto reals = [&](auto field) { return real_column(records, field); };
  auto texts = [&](auto field) {
    py::list l;
    for (const auto& r : records) l.append(field(r));
    return l;
  };
  const CellKey key = results_key(cfg, scenario ? scenario->stem : "none");
  py::dict out;
  out["method"] = texts([&](const IterationRecord&) { return key.method; });
  out["mode"] = texts([&](const IterationRecord&) { return key.mode; });
  out["batch"] = ints([&](const IterationRecord&) { return key.batch; });
  out["pool"] = ints([&](const IterationRecord&) { return key.pool; });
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
  out["scenario"] = texts([&](const IterationRecord&) { return key.scenario; });
  out["model"] = texts([&](const IterationRecord&) { return key.model; });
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
