// alcal.Cell, alcal.identify, alcal.eval: measurements in a sensor's own frame.
#include <pybind11/stl.h>

#include <cmath>
#include <optional>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/calibration_report.hpp"
#include "alcal/io/identification_report.hpp"
#include "alcal/io/measurement_csv.hpp"
#include "alcal/io/sensor_cell_file.hpp"
#include "alcal/model/model.hpp"
#include "bindings.hpp"
#include "convert.hpp"

namespace alcal::python {

using namespace pybind11::literals;

namespace {

// The identification with what it needs to be written as the CLI writes it.
struct Identified {
  CellIdentificationResult result;
  std::string cell_text, report_json;
  std::vector<std::string> rejected_where;
};

RobotSource robot_argument(py::handle robot, const std::optional<std::string>& base,
                           const std::optional<std::string>& tip) {
  if (py::isinstance<py::str>(robot))
    return robot_from_source(robot.cast<std::string>(), base, tip);
  if (base || tip) throw py::value_error("base and tip choose the chain of a robot file (a path)");
  return RobotSource{robot.cast<DhChain>(), std::nullopt};
}

// A (N,) array of whole numbers >= 0.
std::vector<int> ids(py::handle v, Eigen::Index n, const std::string& name) {
  const py::object column = py::module_::import("numpy").attr("asarray")(v).attr("reshape")(-1, 1);
  const Columns c = read_columns(column, 1, name);
  if (c.values.cols() != n)
    throw py::value_error(name + ": " + std::to_string(c.values.cols()) + " rows, q has " +
                          std::to_string(n));
  std::vector<int> out;
  for (Eigen::Index r = 0; r < n; ++r) {
    const double x = c.values(0, r);
    if (x < 0 || x != std::floor(x) || x > 1e9)
      throw py::value_error(name + " row " + std::to_string(r) + ": must be a whole number >= 0");
    out.push_back(int(x));
  }
  return out;
}

MeasurementSet measurements_argument(py::handle obj, const RobotSource& robot,
                                     const std::string& length_unit) {
  const double scale = length_unit_scale(length_unit);
  const int dof = robot.chain.dof();
  if (py::isinstance<py::str>(obj))
    return read_measurements(obj.cast<std::string>(),
                             {.dof = dof, .joint_names = joint_names(robot), .length_scale = scale})
        .set;
  if (!py::isinstance<py::dict>(obj))
    throw py::type_error("measurements: a measurement CSV's path or a dict of arrays");
  const py::dict d = py::reinterpret_borrow<py::dict>(obj);
  for (const auto& [k, v] : d) {
    const std::string key = py::str(k);
    static const char* known[] = {"q",      "xyz",     "pose",     "target",
                                  "config", "station", "sigma_mm", "sigma_deg"};
    if (std::find(std::begin(known), std::end(known), key) == std::end(known))
      throw py::value_error("measurements: unknown key '" + key +
                            "' (q, xyz or pose, target, config, station, sigma_mm, sigma_deg)");
  }
  if (!d.contains("q")) throw py::value_error("measurements: missing key 'q'");
  if (d.contains("xyz") == d.contains("pose"))
    throw py::value_error("measurements: give 'xyz' (point targets) or 'pose' (pose targets)");
  MeasurementSet m;
  m.source = "measurements";
  m.Q = read_columns(d["q"], dof, "measurements['q']", kRadPerDeg).values;
  const Eigen::Index n = m.Q.cols();
  m.kind = d.contains("pose") ? TargetKind::Pose : TargetKind::Point;
  m.Y = m.kind == TargetKind::Pose ? read_poses(d["pose"], "measurements['pose']").values
                                   : read_columns(d["xyz"], 3, "measurements['xyz']").values;
  if (m.Y.cols() != n)
    throw py::value_error("measurements: " + std::to_string(m.Y.cols()) + " observations, q has " +
                          std::to_string(n) + " rows");
  m.Y.topRows(3) *= scale;
  const auto column = [&](const char* key) {
    return d.contains(key) ? ids(d[key], n, std::string("measurements['") + key + "']")
                           : std::vector<int>(std::size_t(n), 0);
  };
  m.target = column("target");
  m.station = column("station");
  if (d.contains("config")) {
    m.config = column("config");
  } else {  // consecutive rows with the same joint values: one configuration
    int config = -1;
    for (Eigen::Index r = 0; r < n; ++r) {
      if (r == 0 || m.Q.col(r) != m.Q.col(r - 1)) ++config;
      m.config.push_back(config);
    }
  }
  m.sigma_mm = Eigen::VectorXd::Zero(n);
  m.sigma_deg = Eigen::VectorXd::Zero(n);
  for (const char* key : {"sigma_mm", "sigma_deg"}) {
    if (!d.contains(key)) continue;
    const py::object v =
        py::module_::import("numpy").attr("asarray")(d[key]).attr("reshape")(-1, 1);
    const Columns c = read_columns(v, 1, std::string("measurements['") + key + "']");
    if (c.values.cols() != n || (c.values.array() < 0).any())
      throw py::value_error(std::string("measurements['") + key + "']: " + std::to_string(n) +
                            " values >= 0 expected");
    (std::string(key) == "sigma_mm" ? m.sigma_mm : m.sigma_deg) =
        c.values.row(0).transpose() * (std::string(key) == "sigma_mm" ? scale : 1.0);
  }
  return m;
}

py::dict block_dict(BlockState state, BlockOutcome outcome, const Eigen::Vector3d& std_mm,
                    const Eigen::Vector3d& std_deg) {
  py::dict d;
  d["state"] = block_state_name(state);
  d["identification"] = outcome == BlockOutcome::Identified       ? "identified"
                        : outcome == BlockOutcome::Unidentifiable ? "unidentifiable"
                                                                  : "given";
  d["std_mm"] = std::vector<double>(std_mm.data(), std_mm.data() + 3);
  d["std_deg"] = std::vector<double>(std_deg.data(), std_deg.data() + 3);
  return d;
}

py::list stations_of(const SensorCell& c) {
  py::list out;
  for (const SensorStation& s : c.stations) {
    py::dict d = block_dict(s.state, s.outcome, s.std_mm, s.std_deg);
    d["station"] = s.station;
    const Eigen::Vector4d q = quaternion_from_rotation(s.base_from_sensor.R);
    d["xyz_mm"] = std::vector<double>(s.base_from_sensor.t.data(), s.base_from_sensor.t.data() + 3);
    d["quat_wxyz"] = std::vector<double>(q.data(), q.data() + 4);
    out.append(d);
  }
  return out;
}

py::list targets_of(const SensorCell& c) {
  py::list out;
  for (const Target& t : c.targets) {
    py::dict d = block_dict(t.state, t.outcome, t.std_mm, t.std_deg);
    d["id"] = t.id;
    d["kind"] = target_kind_name(t.kind);
    d["link"] = t.link == TargetLink::Base ? "base" : "tip";
    d["offset_mm"] = std::vector<double>(t.offset.t.data(), t.offset.t.data() + 3);
    if (t.kind == TargetKind::Pose) {
      const Eigen::Vector4d q = quaternion_from_rotation(t.offset.R);
      d["quat_wxyz"] = std::vector<double>(q.data(), q.data() + 4);
    }
    out.append(d);
  }
  return out;
}

Identified identify_from_measurements(py::handle robot_arg, py::handle measurements,
                                      const std::optional<SensorCell>& cell,
                                      const std::optional<std::string>& base,
                                      const std::optional<std::string>& tip, bool hold_kinematics,
                                      double reject_sigma, const std::string& loss,
                                      const std::string& length_unit, const std::string& compliance,
                                      int harmonics, int gear_harmonics,
                                      const std::vector<double>& gear_ratios) {
  const RobotSource robot = robot_argument(robot_arg, base, tip);
  const MeasurementSet m = measurements_argument(measurements, robot, length_unit);
  if (loss != "huber" && loss != "cauchy" && loss != "none")
    throw py::value_error("loss: '" + loss + "'; expected huber, cauchy or none");
  CellIdentificationOptions o;
  o.hold_kinematics = hold_kinematics;
  o.reject_sigma = reject_sigma;
  o.loss = loss == "cauchy" ? RobustLoss::Cauchy
           : loss == "none" ? RobustLoss::None
                            : RobustLoss::Huber;
  o.link_names = link_names(robot);
  validate_naming_keywords([&] {
    o.joint_errors = {.compliance = compliance_form_from_string(compliance),
                      .harmonics = harmonics,
                      .gear_harmonics = gear_harmonics,
                      .gear_ratios = gear_ratios};
    o.validate();
  });
  const SensorCell start = complete_cell(cell.value_or(SensorCell{}), m, "cell");
  Identified out{identify_with_cell(robot.chain, m, start, o), "", "", {}};
  out.cell_text = identified_cell_text(out.result, m.source);
  out.report_json = observability_json(out.result, m);
  for (const RejectedRow& r : out.result.rejected) out.rejected_where.push_back(m.where(r.row));
  return out;
}

py::dict eval_errors(py::handle robot_arg, py::handle measurements, const SensorCell& cell,
                     const std::optional<std::string>& model_path,
                     const std::optional<std::string>& base, const std::optional<std::string>& tip,
                     const std::string& length_unit) {
  const RobotSource robot = robot_argument(robot_arg, base, tip);
  const MeasurementSet m = measurements_argument(measurements, robot, length_unit);
  const Eigen::MatrixXd tips =
      model_path ? load_model(*model_path).predict_poses(m.Q) : robot.chain.forward_batch(m.Q);
  const auto rows = summarize_target_errors(target_errors(tips, m, cell), m);
  py::dict out;
  const auto column = [&](const char* name, auto get) {
    std::vector<double> v;
    for (const auto& r : rows) v.push_back(double(get(r)));
    out[name] = py::array_t<double>(py::ssize_t(v.size()), v.data());
  };
  column("target", [](const TargetErrorSummary& r) { return r.target; });
  column("n", [](const TargetErrorSummary& r) { return r.n; });
  column("mean_mm", [](const TargetErrorSummary& r) { return r.mean_mm; });
  column("rms_mm", [](const TargetErrorSummary& r) { return r.rms_mm; });
  column("p95_mm", [](const TargetErrorSummary& r) { return r.p95_mm; });
  column("max_mm", [](const TargetErrorSummary& r) { return r.max_mm; });
  column("mean_deg", [](const TargetErrorSummary& r) { return r.mean_deg; });
  column("p95_deg", [](const TargetErrorSummary& r) { return r.p95_deg; });
  column("max_deg", [](const TargetErrorSummary& r) { return r.max_deg; });
  return out;
}

std::string write_report_files(
    const std::string& out, py::handle robot_arg, const std::optional<std::string>& measurements,
    const std::optional<std::string>& cell, const std::optional<std::string>& model,
    const std::optional<std::string>& observability, const std::vector<std::string>& results,
    const std::optional<std::string>& base, const std::optional<std::string>& tip,
    const std::string& length_unit) {
  const RobotSource robot =
      robot_arg.is_none() ? load_robot_source("", {}) : robot_argument(robot_arg, base, tip);
  ReportInputs in =
      report_inputs(robot, {measurements.value_or(""), cell.value_or(""), model.value_or(""),
                            observability.value_or(""), results, length_unit_scale(length_unit)});
  in.command = "python: alcal.report(" + out + ")";
  in.date = report_date();
  in.machine = machine_description();
  const Report r = make_report(in);
  const std::string stem = out.size() > 5 && out.compare(out.size() - 5, 5, ".html") == 0
                               ? out.substr(0, out.size() - 5)
                               : out;
  write_file_atomically(out, r.html);
  write_file_atomically(stem + ".json", r.json);
  return r.json;
}

}  // namespace

void bind_measure(py::module_& m) {
  py::class_<SensorCell>(
      m, "Cell", R"(What lies outside the arm: each sensor station's frame (p_base = R·p_sensor + t)
and each target's offset on its link, each known, unknown or a prior (docs/file-formats.md).)")
      .def(py::init<>(), "An empty cell: identify then takes every station and target as unknown.")
      .def_static("from_file", &load_sensor_cell, "path"_a, "Reads a cell file (TOML).")
      .def_static("from_toml", &parse_sensor_cell, "text"_a, "source"_a = "<string>",
                  "Parses a cell from TOML text; `source` names it in errors.")
      .def(
          "to_toml", [](const SensorCell& c) { return format_sensor_cell(c); },
          "The cell as TOML text (%.17g: it round-trips).")
      .def(
          "save",
          [](const SensorCell& c, const std::string& path) {
            write_file_atomically(path, format_sensor_cell(c));
          },
          "path"_a, "Writes the cell file atomically.")
      .def_property_readonly("stations", &stations_of,
                             "The sensor stations, one dict each (station, xyz_mm, quat_wxyz, "
                             "state, identification, std_mm, std_deg).")
      .def_property_readonly("targets", &targets_of,
                             "The targets, one dict each (id, kind, link, offset_mm, quat_wxyz for "
                             "a pose, state, identification, std_mm, std_deg).")
      .def("__repr__", [](const SensorCell& c) {
        return "<alcal.Cell: " + std::to_string(c.stations.size()) + " stations, " +
               std::to_string(c.targets.size()) + " targets>";
      });

  py::class_<Identified>(m, "CellIdentification",
                         "The result of alcal.identify: the identified robot and cell, and the "
                         "observability report.")
      .def_property_readonly(
          "robot", [](const Identified& i) { return i.result.chain; }, "The identified robot.")
      .def_property_readonly(
          "cell", [](const Identified& i) { return i.result.cell; },
          "The identified cell (with standard deviations).")
      .def_property_readonly(
          "rank", [](const Identified& i) { return i.result.observability.rank; },
          "Identifiable combinations among the estimated parameters.")
      .def_property_readonly(
          "estimated", [](const Identified& i) { return i.result.observability.parameters; },
          "Parameters estimated (kinematic and cell).")
      .def_property_readonly(
          "condition_number", [](const Identified& i) { return i.result.observability.condition; },
          "Scaled condition number over the kept directions.")
      .def_property_readonly(
          "o1", [](const Identified& i) { return i.result.observability.o1; },
          "Borm and Menq's observability index O1.")
      .def_property_readonly(
          "unidentifiable",
          [](const Identified& i) {
            py::list out;
            for (const auto& d : i.result.observability.unidentifiable) {
              py::dict dir;
              for (const auto& [name, w] : d) dir[py::str(name)] = w;
              out.append(dir);
            }
            return out;
          },
          "The truncated directions: {parameter name: weight} each.")
      .def_property_readonly(
          "rejected", [](const Identified& i) { return i.rejected_where; },
          "The rejected rows, as 'file:line' (or 'measurements row N').")
      .def_property_readonly(
          "still_joints", [](const Identified& i) { return i.result.still_joints; },
          "Active joints that never moved (held).")
      .def_property_readonly(
          "rms_mm", [](const Identified& i) { return i.result.rms_mm; },
          "RMS distance of the kept rows after the fit [mm].")
      .def_property_readonly(
          "cell_toml", [](const Identified& i) { return i.cell_text; },
          "The identified cell as `identify --cell-out` writes it.")
      .def_property_readonly(
          "report_json", [](const Identified& i) { return i.report_json; },
          "The observability report as `identify` writes it (JSON text).")
      .def("__repr__", [](const Identified& i) {
        return "<alcal.CellIdentification: rank " + std::to_string(i.result.observability.rank) +
               " of " + std::to_string(i.result.observability.parameters) + ", rms " +
               std::to_string(i.result.rms_mm) + " mm>";
      });

  m.def("identify", &identify_from_measurements, "robot"_a, "measurements"_a, "cell"_a = py::none(),
        py::kw_only(), "base"_a = py::none(), "tip"_a = py::none(), "hold_kinematics"_a = false,
        "reject_sigma"_a = 4.0, "loss"_a = "huber", "length_unit"_a = "mm", "compliance"_a = "none",
        "harmonics"_a = 0, "gear_harmonics"_a = 0, "gear_ratios"_a = std::vector<double>{},
        R"(Identifies the robot and the cell from measurements in the sensor's frame, as
`alcal identify --measurements` (docs/measurements.md); compliance ("none", "lumped" or "joints"),
harmonics, gear_harmonics and gear_ratios add joint errors beside the geometry, as
--compliance, --harmonics, --gear-harmonics and --gear-ratios.

robot: a robot file's path (base, tip choose a URDF chain; its joint names name the
  parameters) or a Robot.
measurements: a measurement CSV's path, or a dict of arrays: q (N, dof) [deg], xyz (N, 3)
  or pose (N, 7) in the sensor frame, and optionally target, config, station (N,),
  sigma_mm, sigma_deg (N,).
cell: a SensorCell (known, unknown and prior blocks); None: every station and target unknown.
ValueError names the key, row or field at fault.)");
  m.def("report", &write_report_files, "out"_a, "robot"_a = py::none(), py::kw_only(),
        "measurements"_a = py::none(), "cell"_a = py::none(), "model"_a = py::none(),
        "observability"_a = py::none(), "results"_a = std::vector<std::string>{},
        "base"_a = py::none(), "tip"_a = py::none(), "length_unit"_a = "mm",
        R"(Writes the calibration report, as `alcal report`: `out` (HTML, self-contained) and
<stem>.json beside it; returns the JSON text.

robot: the nominal robot (a path, with base and tip for a URDF chain, or a Robot; None: the
  iCub arm). measurements, cell, model: held-out measurements, the identified cell and the
  calibrated model (.alm or a robot file); observability: identify's report;
  results: calibrate's results files.)");
  m.def("eval", &eval_errors, "robot"_a, "measurements"_a, "cell"_a, py::kw_only(),
        "model"_a = py::none(), "base"_a = py::none(), "tip"_a = py::none(), "length_unit"_a = "mm",
        R"(Per-target errors of the robot's kinematics (or a model file's poses) on measurements
seen through the cell, as `alcal eval --measurements --cell`: a dict of arrays target, n,
mean_mm, rms_mm, p95_mm, max_mm, mean_deg, p95_deg, max_deg (one row per target, then -1
for all; the angle columns NaN for point targets).)");
}

}  // namespace alcal::python
