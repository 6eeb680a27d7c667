#pragma once
// Flange poses from target rows: what a hybrid model's correction network learns from when
// the cell measures targets instead of the hand's pose. For each configuration, the
// correction of the chain's flange pose (t + dt, R·Exp(δω); dt in the base frame [mm], δω
// in the flange frame) that best explains its rows seen through the cell, by least squares
// over every point target (p = t + dt + R·Exp(δω)·o); a pose target gives the flange pose
// directly (its measured pose composed with its offset's inverse; several are averaged).
// Where the rows leave part of the correction free — one point target says nothing of the
// rotations about lines through it, two nothing of the one about the line joining them —
// the free part is the chain's own: no rotation is invented to explain what a translation
// explains. Three targets not on a line determine the whole pose.
#include <Eigen/Core>
#include <vector>

#include "alcal/kinematics/serial_chain.hpp"
#include "alcal/measure/cell.hpp"

namespace alcal {

struct FlangeLabels {
  std::vector<int> config;  // configuration id of each column, in order of first appearance
  Eigen::MatrixXd Q;        // dof × n
  Eigen::MatrixXd Y;        // 7 × n flange poses (x, y, z, qw, qx, qy, qz) in the base frame
};

// The labels of every configuration of m with a row of a target on the tip (rows of
// targets on the base say nothing of the arm). Throws ConfigError for a row whose target
// or station is not in `cell`.
FlangeLabels flange_labels(const SerialChain& chain, const SensorCell& cell,
                           const MeasurementSet& m);

}  // namespace alcal
