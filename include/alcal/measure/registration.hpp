#pragma once
// The starting point of identification without a guess from the user: each unknown
// sensor frame by rigid point-set registration (Kabsch, SVD) of the measured points
// against the nominal arm's, alternating with a linear least-squares solve for the
// unknown target offsets, trimmed so that a few gross rows cannot spoil it.
#include <Eigen/Core>
#include <vector>

#include "alcal/kinematics/serial_chain.hpp"
#include "alcal/measure/cell.hpp"

namespace alcal {

// The rigid transform T minimizing Σ w_i |T·from_i − to_i|² (Kabsch with the reflection
// excluded). from, to: 3 × N, N ≥ 3 points not all on a line; w: N weights (empty: 1).
Pose fit_rigid_transform(const Eigen::Matrix3Xd& from, const Eigen::Matrix3Xd& to,
                         const Eigen::VectorXd& w = {});

struct Registration {
  SensorCell cell;       // the unknown blocks registered; the rest as given
  double rms_mm = 0;     // position residual of the inlier rows
  double median_mm = 0;  // median position residual of all rows
  int inliers = 0;       // rows kept by the trimming
};

// Registers the unknown stations and targets of `cell` against `chain`'s nominal
// kinematics. Throws ConfigError when a station has fewer than 3 configurations, or
// when its points are degenerate (all on a line).
Registration register_cell(const SerialChain& chain, const MeasurementSet& m,
                           const SensorCell& cell);

}  // namespace alcal
