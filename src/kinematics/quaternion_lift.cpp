#include "alcal/kinematics/quaternion_lift.hpp"

#include <Eigen/Geometry>

namespace alcal {

Eigen::Vector4d continuous_quaternion(const SerialChain& chain, const double* q) {
  // Each factor is continuous in its joint value: AngleAxis → quaternion takes the half
  // angle directly, (cos(v/2), sin(v/2)·axis), with no sign canonicalization.
  Eigen::Quaterniond r(chain.base().R);
  int j = 0;
  for (const ChainLink& link : chain.links()) {
    const double v = link.offset + (link.fixed ? link.fixed_value : q[j++]);
    if (link.shape == LinkShape::Dh) {
      r = r * Eigen::Quaterniond(Eigen::AngleAxisd(v, Eigen::Vector3d::UnitZ())) *
          Eigen::Quaterniond(Eigen::AngleAxisd(link.alpha, Eigen::Vector3d::UnitX()));
    } else {
      r = r * Eigen::Quaterniond(link.origin.R);
      if (!link.prismatic)  // a fixed link's motion is at its fixed value
        r = r * Eigen::Quaterniond(Eigen::AngleAxisd(v, link.axis.normalized()));
    }
  }
  return {r.w(), r.x(), r.y(), r.z()};
}

void lift_quaternions(const SerialChain& chain, const Eigen::MatrixXd& Q, Eigen::MatrixXd& poses) {
  for (Eigen::Index k = 0; k < Q.cols(); ++k) {
    const Eigen::Vector4d c = continuous_quaternion(chain, Q.col(k).data());
    if (c.dot(poses.col(k).segment<4>(3)) < 0) poses.col(k).segment<4>(3) *= -1;
  }
}

}  // namespace alcal
