#pragma once
// The rotation vector of R (its logarithm): how the tests measure orientation gaps
// independently of the library's own error measures.
#include <Eigen/Geometry>

namespace alcal::test {

inline Eigen::Vector3d rotation_log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

}  // namespace alcal::test
