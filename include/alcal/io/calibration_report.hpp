#pragma once
// The calibration report: one self-contained HTML file (inline SVG figures and CSS, no
// script, nothing loaded from anywhere) and the same content as JSON. From what a command
// has: the measurements and their errors before and after calibration, the identification's
// observability report, calibration result tables.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "alcal/io/experiment.hpp"
#include "alcal/io/json_value.hpp"
#include "alcal/io/robot_source.hpp"
#include "alcal/measure/target_errors.hpp"

namespace alcal {

struct ReportInputs {
  // What was run.
  std::string command, date, machine, seed;
  std::string robot_name;
  // The measurements the errors are of, the robot's joint names and limits [rad].
  std::optional<MeasurementSet> measurements;
  std::vector<std::string> joint_names;
  Eigen::VectorXd lower, upper;
  // Per row of the measurements: the nominal arm with its cell fitted, and the calibrated
  // model (either may be missing).
  std::optional<TargetErrors> before, after;
  // Which measurements these are ("the 280 fitting rows identify kept"); empty: held-out.
  std::string error_rows;
  // The observability report (observability_json's content).
  std::optional<JsonValue> observability;
  std::vector<ResultRow> results;  // parse_results (experiment.hpp)
};

// What `alcal report` reads: held-out measurements (with the calibrated model: a .alm
// model or a robot file, and the identified cell), an observability report, results files.
struct ReportFiles {
  std::string measurements, cell, model, observability;
  std::vector<std::string> results;
  double length_scale = 1;  // mm per unit of the measurement file
};
// The inputs from those files: the errors before (the nominal arm, its cell fitted to the
// measurements) and after, the observability report, the results. `nominal` is the robot
// file the model was calibrated from (URDF joint names name the joints).
ReportInputs report_inputs(const RobotSource& nominal, const ReportFiles& files);

struct Report {
  std::string html, json;
};

// Throws ConfigError when there is nothing to report.
Report make_report(const ReportInputs& in);

// The machine's description for reports: CPU model, cores, OS.
std::string machine_description();
// The date for reports: SOURCE_DATE_EPOCH when set (reproducible bytes), else now (UTC).
std::string report_date();

}  // namespace alcal
