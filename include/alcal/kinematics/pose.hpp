#pragma once
// Rigid poses and their 7-number form (x, y, z [mm], qw, qx, qy, qz with qw >= 0).
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace alcal {

using Vector7d = Eigen::Matrix<double, 7, 1>;

// A rigid transform: rotation R and translation t [mm].
struct Pose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Pose compose(const Pose& b) const { return {R * b.R, R * b.t + t}; }
  Pose inverse() const { return {R.transpose(), -(R.transpose() * t)}; }
  Eigen::Vector3d act(const Eigen::Vector3d& p) const { return R * p + t; }
};

// Unit quaternion (w, x, y, z) of a rotation matrix by Shepperd's method: the
// largest of 1+trace and 1+2 R_ii - trace is taken under the square root, so the
// result stays accurate near 180° (where the thesis's Eq. 4.3–4.4 loses precision).
// The sign is chosen so that w >= 0.
Eigen::Vector4d quaternion_from_rotation(const Eigen::Matrix3d& R);

// The thesis's Eq. (4.3)–(4.4), kept for comparison only: ill-conditioned near w = 0.
Eigen::Vector4d quaternion_from_rotation_thesis(const Eigen::Matrix3d& R);

// Rotation matrix of a (not necessarily normalized) quaternion (w, x, y, z).
Eigen::Matrix3d rotation_from_quaternion(const Eigen::Vector4d& q);

// Pose → (x, y, z, qw, qx, qy, qz).
Vector7d pose_vector(const Pose& p);

// Normalizes the quaternion part of a predicted pose vector and flips it to qw >= 0.
// With `clip` the thesis's rule is applied first (components > 1 are set to 1).
void normalize_pose_quaternion(double* pose7, bool clip = false);

}  // namespace alcal
