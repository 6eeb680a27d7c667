#pragma once
// A simulated sensor: what a cell's first station measures of a true robot's targets,
// with independent noise per target (for trying a tracker log out, and for tests).
#include "alcal/core/rng.hpp"
#include "alcal/kinematics/true_robot.hpp"
#include "alcal/measure/cell.hpp"

namespace alcal {

// Every target of `cell` (one kind) at every column of Q (dof × N [rad], visited in order);
// position noise N(0, σ²) per axis and a small rotation for pose targets. Throws
// ConfigError for a cell without a station or target, or with targets of both kinds.
MeasurementSet simulate_measurements(const TrueRobot& truth, const Eigen::MatrixXd& Q,
                                     const SensorCell& cell, const MeasurementNoise& noise,
                                     Rng& rng);

}  // namespace alcal
