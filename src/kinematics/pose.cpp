#include "alcal/kinematics/pose.hpp"

#include <algorithm>
#include <cmath>

namespace alcal {

Eigen::Vector4d quaternion_from_rotation(const Eigen::Matrix3d& R) {
  const double tr = R.trace();
  // Pick the largest of 4w², 4x², 4y², 4z² (each = 1 + ... below) as the pivot.
  const double c[4] = {1 + tr, 1 + 2 * R(0, 0) - tr, 1 + 2 * R(1, 1) - tr, 1 + 2 * R(2, 2) - tr};
  const int k = static_cast<int>(std::max_element(c, c + 4) - c);
  const double s = 2.0 * std::sqrt(c[k]);  // = 4 |q_k|
  Eigen::Vector4d q;
  switch (k) {
    case 0:
      q << s / 4, (R(2, 1) - R(1, 2)) / s, (R(0, 2) - R(2, 0)) / s, (R(1, 0) - R(0, 1)) / s;
      break;
    case 1:
      q << (R(2, 1) - R(1, 2)) / s, s / 4, (R(0, 1) + R(1, 0)) / s, (R(0, 2) + R(2, 0)) / s;
      break;
    case 2:
      q << (R(0, 2) - R(2, 0)) / s, (R(0, 1) + R(1, 0)) / s, s / 4, (R(1, 2) + R(2, 1)) / s;
      break;
    default:
      q << (R(1, 0) - R(0, 1)) / s, (R(0, 2) + R(2, 0)) / s, (R(1, 2) + R(2, 1)) / s, s / 4;
      break;
  }
  q.normalize();
  if (q[0] < 0) q = -q;
  return q;
}

Eigen::Vector4d quaternion_from_rotation_thesis(const Eigen::Matrix3d& R) {
  auto sgn = [](double x) { return x > 0 ? 1.0 : -1.0; };
  auto root = [](double x) { return std::sqrt(std::max(0.0, x)); };
  Eigen::Vector4d q;
  q << 0.5 * root(R(0, 0) + R(1, 1) + R(2, 2) + 1),
      0.5 * sgn(R(2, 1) - R(1, 2)) * root(R(0, 0) - R(1, 1) - R(2, 2) + 1),
      0.5 * sgn(R(0, 2) - R(2, 0)) * root(R(1, 1) - R(2, 2) - R(0, 0) + 1),
      0.5 * sgn(R(1, 0) - R(0, 1)) * root(R(2, 2) - R(0, 0) - R(1, 1) + 1);
  return q;
}

Eigen::Matrix3d rotation_from_quaternion(const Eigen::Vector4d& q) {
  const Eigen::Quaterniond e(q[0], q[1], q[2], q[3]);
  return e.normalized().toRotationMatrix();
}

Vector7d pose_vector(const Pose& p) {
  Vector7d v;
  v.head<3>() = p.t;
  v.tail<4>() = quaternion_from_rotation(p.R);
  return v;
}

void normalize_pose_quaternion(double* pose7, bool clip) {
  double* q = pose7 + 3;
  if (clip)
    for (int i = 0; i < 4; ++i) q[i] = std::min(q[i], 1.0);
  double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!(n > 0)) {  // a zero (or NaN) prediction has no direction: take the identity
    q[0] = 1, q[1] = q[2] = q[3] = 0;
    return;
  }
  if (q[0] < 0) n = -n;
  for (int i = 0; i < 4; ++i) q[i] /= n;
}

}  // namespace alcal
