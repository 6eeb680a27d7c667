#include "measurement_commands.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/core/rng.hpp"
#include "alcal/io/identification_report.hpp"
#include "alcal/io/json_value.hpp"
#include "alcal/io/measurement_csv.hpp"
#include "alcal/io/sensor_cell_file.hpp"
#include "alcal/measure/flange_labels.hpp"
#include "alcal/measure/simulated_cell.hpp"
#include "alcal/model/model.hpp"
#include "report_command.hpp"

namespace alcal::cli {

MeasurementFile read_measurement_option(const MeasurementOptions& o, const RobotSource& robot) {
  double scale = 1;
  try {
    scale = length_unit_scale(o.length_unit);
  } catch (const ConfigError& e) {
    throw ConfigError(std::string("--length-unit: ") + e.what());
  }
  MeasurementFile f = read_measurements(
      o.measurements,
      {.dof = robot.chain.dof(), .joint_names = joint_names(robot), .length_scale = scale});
  for (const std::string& c : f.unused_columns)
    fmt::print(stderr, "{}: column '{}' is not read\n", o.measurements, c);
  return f;
}

Dataset flange_dataset(const RobotSource& robot, const MeasurementOptions& o) {
  const MeasurementFile f = read_measurement_option(o, robot);
  const SensorCell cell = load_sensor_cell(o.cell);
  for (const SensorStation& st : cell.stations)
    if (st.state != BlockState::Known)
      fmt::print(stderr,
                 "{}: station {} is {}; its frame is taken as given (identify the cell first: "
                 "identify --measurements --cell-out)\n",
                 o.cell, st.station, block_state_name(st.state));
  FlangeLabels labels;
  try {
    labels = flange_labels(robot.chain, cell, f.set);
  } catch (const ConfigError& e) {
    throw ConfigError("--measurements with --cell " + o.cell + ": " + e.what());
  }
  if (labels.Q.cols() == 0)
    throw ConfigError("--measurements " + o.measurements +
                      ": no row of a target on the tip in --cell " + o.cell);
  Dataset d;
  d.Q = std::move(labels.Q);
  d.Y = std::move(labels.Y);
  return d;
}

namespace {

std::string stem_path(const std::string& path) {
  const std::filesystem::path p(path);
  return (p.parent_path() / p.stem()).string();
}

void print_report(const CellIdentificationResult& r, const MeasurementSet& m,
                  const CellIdentificationOptions& o) {
  const Observability& ob = r.observability;
  for (int j : r.still_joints)
    fmt::print(
        "joint {} ({}) never moves (range {:.4f} deg < {} deg): its zero is held at nominal\n", j,
        o.link_names.empty() ? "q" + std::to_string(j)
                             : o.link_names[std::size_t(r.chain.active_link(j))],
        (m.Q.row(j).maxCoeff() - m.Q.row(j).minCoeff()) * 180 / 3.14159265358979323846,
        o.still_joint_deg);
  std::vector<std::string> held;
  for (const ParameterReport& p : r.parameters)
    if (p.role == ParameterRole::HeldGauge) held.push_back(p.name);
  if (!held.empty()) {
    std::string list;
    for (const auto& h : held) list += (list.empty() ? "" : ", ") + h;
    fmt::print("held at nominal by the gauge (the cell's frames take them): {}\n", list);
  }
  if (r.cell.gravity_in_sensor && r.chain.joint_errors()) {
    const Eigen::Vector3d& g = r.chain.gravity();
    fmt::print(
        "gravity in the base frame, from the cell's sensor frame: {:.6g}, {:.6g}, {:.6g} "
        "m/s^2\n",
        g.x(), g.y(), g.z());
  }
  fmt::print(
      "observability: rank {} of {} estimated parameters, scaled condition number {:.4g}, "
      "O1 {:.4g}\n",
      ob.rank, ob.parameters, ob.condition, ob.o1);
  print_unidentifiable(ob.unidentifiable);
  if (!r.rejected.empty()) {
    fmt::print("rejected {} rows beyond {} sigma:\n", r.rejected.size(), o.reject_sigma);
    for (const RejectedRow& row : r.rejected)
      fmt::print("  {}: {:.3f} mm{} ({:.1f} sigma)\n", m.where(row.row), row.residual_mm,
                 m.kind == TargetKind::Pose ? fmt::format(", {:.3f} deg", row.residual_deg) : "",
                 row.sigmas);
  }
  for (const std::string& w : r.warnings) fmt::print(stderr, "warning: {}\n", w);
}

}  // namespace

void add_measurement_options(CLI::App* c, MeasurementOptions& o, const char* cell_help) {
  c->add_option("--measurements", o.measurements,
                "measurement CSV: q0..q{n-1},target,x,y,z[,qw,qx,qy,qz] in the sensor's frame "
                "(docs/file-formats.md)")
      ->check(CLI::ExistingFile);
  c->add_option("--cell", o.cell, cell_help)->check(CLI::ExistingFile);
  c->add_option("--length-unit", o.length_unit, "length unit of the measurement CSV: mm, m or in")
      ->capture_default_str();
}

void add_identify_measurement_options(CLI::App* c, IdentifyMeasurementOptions& o) {
  add_measurement_options(
      c, o.in,
      "cell file (TOML: sensor frame, targets, each known, unknown or prior); omitted: the "
      "sensor frame and every target offset unknown");
  c->add_option(
      "--cell-out", o.cell_out,
      "with --measurements: the identified cell (TOML), written with standard deviations");
  c->add_flag("--hold-kinematics", o.id.hold_kinematics,
              "with --measurements: fit the cell only, the arm at nominal (the error before "
              "calibration, or registering another tracker station)");
  c->add_option("--reject-sigma", o.id.reject_sigma,
                "with --measurements: drop rows whose residual exceeds this many sigma after the "
                "fit (0 keeps every row)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  add_report_option(c, o.report);
  c->add_option("--predict-on", o.predict_on,
                "with --measurements: a measurement CSV of the same cell (e.g. noise-free test "
                "poses) on which to print the RMS target error the fit's covariance predicts")
      ->check(CLI::ExistingFile);
  c->add_option("--loss", o.loss, "with --measurements: huber | cauchy | none (robust weights)")
      ->check(CLI::IsMember({"huber", "cauchy", "none"}))
      ->capture_default_str();
}

namespace {

// The rows of `m` that identification kept (not rejected).
MeasurementSet kept_rows(const CellIdentificationResult& r, const MeasurementSet& m) {
  std::vector<char> kept(std::size_t(m.size()), 1);
  for (const RejectedRow& row : r.rejected) kept[std::size_t(row.row)] = 0;
  std::vector<Eigen::Index> rows;
  for (Eigen::Index k = 0; k < m.size(); ++k)
    if (kept[std::size_t(k)]) rows.push_back(k);
  return measurement_rows(m, rows);
}

}  // namespace

int identify_measurements(const RobotOption& robot_option, const IdentifyMeasurementOptions& o,
                          const std::string& out) {
  if (o.cell_out.empty()) throw ConfigError("--measurements needs --cell-out");
  if (out.empty() && !o.id.hold_kinematics) throw ConfigError("--out is required");
  const RobotSource robot = load_robot_file(robot_option.path, robot_option);
  const MeasurementFile f = read_measurement_option(o.in, robot);
  const MeasurementSet& m = f.set;
  SensorCell cell;
  if (!o.in.cell.empty()) cell = load_sensor_cell(o.in.cell);
  cell = complete_cell(cell, m, o.in.cell.empty() ? "the cell" : o.in.cell);
  CellIdentificationOptions id = o.id;
  id.loss = o.loss == "cauchy" ? RobustLoss::Cauchy
            : o.loss == "none" ? RobustLoss::None
                               : RobustLoss::Huber;
  id.link_names = link_names(robot);
  if (id.reject_sigma > 0 && id.reject_sigma < 1)
    throw ConfigError("--reject-sigma must be 0 or >= 1");
  std::optional<MeasurementFile> predict_on;
  if (!o.predict_on.empty()) {
    MeasurementOptions p = o.in;
    p.measurements = o.predict_on;
    predict_on = read_measurement_option(p, robot);
    id.predict_on = &predict_on->set;
  }
  const CellIdentificationResult r = identify_with_cell(robot.chain, m, cell, id);
  const auto configs = configuration_ids(m).size();
  fmt::print(
      "{}{} from {} configurations ({} {} rows) in {} iterations\n",
      o.id.hold_kinematics ? "fitted the cell of the nominal arm"
                           : "identified the arm and the cell",
      o.id.hold_kinematics ? "" : fmt::format(" ({} parameters)", r.observability.parameters),
      configs, m.size(), target_kind_name(m.kind), r.iterations);
  print_report(r, m, id);
  fmt::print(
      "registration of the nominal arm: {:.3f} mm median distance; after the fit: rms "
      "{:.4f} mm{} over {} kept rows (residual scale {:.4f} mm per axis)\n",
      r.registration.median_mm, r.rms_mm,
      m.kind == TargetKind::Pose ? fmt::format(" / {:.4f} deg", r.rms_deg) : "",
      r.observability.measurements, r.residual_scale_mm);
  if (predict_on)
    fmt::print(
        "linearized prediction on {}: rms {:.6g} mm (the identified parameters' share of "
        "the target error)\n",
        o.predict_on, r.predicted_rms_mm);
  // A URDF (or a TOML of origin links) cannot hold joint errors: the file gets the
  // geometry identified beside them, and the user its error exactly as written.
  SerialChain written = r.chain;
  if (!out.empty() && r.chain.joint_errors() && (is_urdf_file(out) || !r.chain.all_dh())) {
    written = r.chain.with_joint_errors(nullptr);
    const MeasurementSet used = kept_rows(r, m);
    const auto rms = [&](const SerialChain& chain) {
      return summarize_target_errors(target_errors(chain.forward_batch(used.Q), used, r.cell), used)
          .back()
          .rms_mm;
    };
    fmt::print(
        stderr,
        "warning: {} cannot hold the joint errors of --compliance and --harmonics; it gets the "
        "geometry identified beside them, whose rms on the kept rows is {:.4f} mm as written "
        "({:.4f} mm with the joint errors; identify without them for the best geometry alone)\n",
        out, rms(written), rms(r.chain));
  }
  // Everything is formatted before the first file is written.
  const std::string robot_text = out.empty() ? "" : robot_source_text(robot, written, out);
  const std::string cell_text = identified_cell_text(r, m.source);
  const std::string json = observability_json(r, m);
  const std::string json_path = stem_path(out.empty() ? o.cell_out : out) + ".observability.json";
  if (!out.empty()) write_file_atomically(out, robot_text);
  write_file_atomically(o.cell_out, cell_text);
  write_file_atomically(json_path, json);
  fmt::print("wrote {}{}, {}\n", out.empty() ? "" : out + ", ", o.cell_out, json_path);
  if (!o.report.empty()) {
    ReportInputs in;
    in.robot_name = robot.chain.name();
    in.joint_names = joint_names(robot);
    in.lower = robot.chain.lower();
    in.upper = robot.chain.upper();
    // The rows identification kept; before: the nominal arm with only its cell fitted
    // (identify --hold-kinematics), after: the identified arm.
    const MeasurementSet used = kept_rows(r, m);
    CellIdentificationOptions hold = id;
    hold.hold_kinematics = true;
    hold.predict_on = nullptr;
    hold.reject_sigma = 0;
    const CellIdentificationResult nominal_fit = identify_with_cell(robot.chain, used, cell, hold);
    in.before = target_errors(robot.chain.forward_batch(used.Q), used, nominal_fit.cell);
    if (!o.id.hold_kinematics)
      in.after = target_errors(r.chain.forward_batch(used.Q), used, r.cell);
    in.error_rows = fmt::format(
        "the {} fitting rows identification kept{}", used.size(),
        r.rejected.empty() ? "" : fmt::format(" ({} rejected rows left out)", r.rejected.size()));
    in.measurements = used;
    in.observability = parse_json(json, json_path);
    write_report(o.report, in);
  }
  return 0;
}

int eval_measurements(const RobotOption& robot_option, const MeasurementOptions& o,
                      const std::string& model_path, const std::string& out,
                      const std::string& report) {
  if (o.cell.empty())
    throw ConfigError("--measurements needs --cell (e.g. from identify --cell-out)");
  const RobotSource robot = load_robot_file(robot_option.path, robot_option);
  const MeasurementFile f = read_measurement_option(o, robot);
  const MeasurementSet& m = f.set;
  const SensorCell cell = load_sensor_cell(o.cell);
  for (Eigen::Index r = 0; r < m.size(); ++r) {
    if (!cell.station(m.station[std::size_t(r)]))
      throw ConfigError(m.where(r) + ": station " + std::to_string(m.station[std::size_t(r)]) +
                        " is not in --cell " + o.cell);
    if (!cell.target(m.target[std::size_t(r)]))
      throw ConfigError(m.where(r) + ": target " + std::to_string(m.target[std::size_t(r)]) +
                        " is not in --cell " + o.cell);
  }
  Eigen::MatrixXd tips;
  if (model_path.empty()) {
    tips = robot.chain.forward_batch(m.Q);
  } else {
    const Model model = load_model_option(model_path, robot_option, true);
    tips = model.predict_poses(m.Q);
  }
  const TargetErrors errors = target_errors(tips, m, cell);
  const auto rows = summarize_target_errors(errors, m);
  fmt::print("{:>6} {:>6} {:>10} {:>10} {:>10} {:>10}{}\n", "target", "n", "mean_mm", "rms_mm",
             "p95_mm", "max_mm",
             m.kind == TargetKind::Pose
                 ? fmt::format(" {:>10} {:>10} {:>10}", "mean_deg", "p95_deg", "max_deg")
                 : "");
  for (const auto& r : rows)
    fmt::print("{:>6} {:>6} {:>10.4f} {:>10.4f} {:>10.4f} {:>10.4f}{}\n",
               r.target < 0 ? "all" : std::to_string(r.target), r.n, r.mean_mm, r.rms_mm, r.p95_mm,
               r.max_mm,
               m.kind == TargetKind::Pose
                   ? fmt::format(" {:>10.4f} {:>10.4f} {:>10.4f}", r.mean_deg, r.p95_deg, r.max_deg)
                   : "");
  if (!out.empty()) write_file_atomically(out, format_target_errors(rows));
  if (!report.empty()) {
    ReportInputs in;
    in.robot_name = robot.chain.name();
    in.joint_names = joint_names(robot);
    in.lower = robot.chain.lower();
    in.upper = robot.chain.upper();
    in.after = errors;
    in.measurements = m;
    write_report(report, in);
  }
  return 0;
}

std::string simulate_measurements(const TrueRobot& truth, const Eigen::MatrixXd& Q,
                                  const std::string& cell_path, const SensorCell& cell,
                                  const SensorNoise& noise, Rng& rng) {
  if (cell_path.empty())
    return format_measurements(alcal::simulate_measurements(truth, Q, cell, noise, rng));
  try {
    return format_measurements(
        alcal::simulate_measurements(truth, Q, load_sensor_cell(cell_path), noise, rng));
  } catch (const ConfigError& e) {
    throw ConfigError("--cell " + cell_path + ": " + e.what());
  }
}

}  // namespace alcal::cli
