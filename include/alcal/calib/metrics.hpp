#pragma once
// Pose error metrics of the thesis (§4.4) plus the geodesic rotation angle.
#include <Eigen/Core>

namespace alcal {

struct PoseErrors {
  double position_mm = 0;   // mean ||p̂ - p|| [mm]                  (Eq. 4.12)
  double angular_rad = 0;   // mean arccos|q̂·q| [rad]               (Eq. 4.13)
  double geodesic_deg = 0;  // mean rotation angle 2·arccos|q̂·q| [deg]
};

// predicted, truth: 7 × N poses (x,y,z,qw,qx,qy,qz); predicted quaternions are
// normalized here (a no-op for the outputs of Model::predict_poses).
PoseErrors pose_errors(const Eigen::MatrixXd& predicted, const Eigen::MatrixXd& truth);

}  // namespace alcal
