#pragma once
// `alcal calibrate --replay`: the active-learning loop on a recorded measurement log.
#include <string>

#include "alcal/calib/calibration.hpp"
#include "alcal/io/scenario_file.hpp"
#include "measurement_commands.hpp"

namespace alcal::cli {

struct ReplayOptions {
  MeasurementOptions in;  // --replay (the log), --cell, --length-unit
  double test_fraction = 0.5;
  double reject_sigma = 4;
};
// Adds --replay, --test-fraction and the cell's options to `calibrate`.
void add_replay_options(CLI::App* c, ReplayOptions& o);
// Runs the replay of c's schedule and method and writes `out` and its timing file.
int replay_calibration(const CalibrationConfig& c, const RobotOption& robot, const ReplayOptions& o,
                       const std::string& out);
// calibrate --scenario with a cell: the same loop through the scenario's simulated cell.
int simulated_cell_calibration(const CalibrationConfig& c, const Scenario& scenario,
                               double reject_sigma, const std::string& out);

}  // namespace alcal::cli
