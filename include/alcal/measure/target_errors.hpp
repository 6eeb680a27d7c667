#pragma once
// How far a model's target predictions are from measured targets: per row, and the
// summary `alcal eval` writes (per target, then all targets together).
#include <Eigen/Core>
#include <vector>

#include "alcal/measure/cell.hpp"

namespace alcal {

// Per row of `m`: the distance [mm] and, for pose targets, the rotation angle [deg]
// between the prediction (`tip_poses`: 7 × M poses of the target's link, x..qz) and the
// measurement mapped into the base frame by `cell`.
struct TargetErrors {
  Eigen::VectorXd position_mm, rotation_deg;
};
TargetErrors target_errors(const Eigen::MatrixXd& tip_poses, const MeasurementSet& m,
                           const SensorCell& cell);

// Per target id (ascending), then all targets together (id -1); p95 by nearest rank.
struct TargetErrorSummary {
  int target = -1;
  Eigen::Index n = 0;
  double mean_mm = 0, rms_mm = 0, p95_mm = 0, max_mm = 0;
  double mean_deg = 0, p95_deg = 0, max_deg = 0;  // NaN for point targets
};
std::vector<TargetErrorSummary> summarize_target_errors(const TargetErrors& e,
                                                        const MeasurementSet& m);

}  // namespace alcal
