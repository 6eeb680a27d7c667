#pragma once
// The measurement side of `alcal identify`, `alcal eval` and `alcal sample`: tracker and
// camera logs in the sensor's frame with the cell (sensor frames, target offsets).
#include <CLI/CLI.hpp>
#include <string>

#include "alcal/core/rng.hpp"
#include "alcal/io/measurement_csv.hpp"
#include "alcal/kinematics/true_robot.hpp"
#include "alcal/measure/cell_identification.hpp"
#include "alcal/measure/simulated_cell.hpp"
#include "cli_common.hpp"

namespace alcal::cli {

struct MeasurementOptions {
  std::string measurements, cell, length_unit = "mm";
};
// --measurements, --cell, --length-unit.
void add_measurement_options(CLI::App* c, MeasurementOptions& o, const char* cell_help);
// The --measurements file for `robot` (its joint names accepted), --length-unit applied;
// the columns it does not read are listed on stderr.
MeasurementFile read_measurement_option(const MeasurementOptions& o, const RobotSource& robot);

// train --hybrid --measurements: the flange poses the rows of --measurements give through
// --cell (measure/flange_labels.hpp) with `robot`'s kinematics, one per configuration.
// Throws ConfigError when a row's station or target is not in the cell, or no row is of
// a target on the tip.
Dataset flange_dataset(const RobotSource& robot, const MeasurementOptions& o);

struct IdentifyMeasurementOptions {
  MeasurementOptions in;
  std::string cell_out, predict_on, report;
  std::string loss = "huber";
  CellIdentificationOptions id;
};
void add_identify_measurement_options(CLI::App* c, IdentifyMeasurementOptions& o);
int identify_measurements(const RobotOption& robot, const IdentifyMeasurementOptions& o,
                          const std::string& out);

// eval: per-target errors of --robot's kinematics (or --model's poses) through the cell.
int eval_measurements(const RobotOption& robot, const MeasurementOptions& o,
                      const std::string& model, const std::string& out,
                      const std::string& report = "");

// sample --label --cell, or a scenario's cell: the targets of the cell file at cell_path
// (empty: `cell`) seen from its first station, with `noise`.
std::string simulate_measurements(const TrueRobot& truth, const Eigen::MatrixXd& Q,
                                  const std::string& cell_path, const SensorCell& cell,
                                  const SensorNoise& noise, Rng& rng);

}  // namespace alcal::cli
