#include "alcal/kinematics/pose.hpp"

#include <doctest/doctest.h>

#include <cmath>

#include "alcal/core/rng.hpp"

using namespace alcal;

namespace {
double rotation_error(const Eigen::Matrix3d& R) {
  const Eigen::Vector4d q = quaternion_from_rotation(R);
  return (rotation_from_quaternion(q) - R).cwiseAbs().maxCoeff();
}
Eigen::Matrix3d rot(double angle, Eigen::Vector3d axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}
}  // namespace

TEST_CASE("quaternions reproduce rotations at and near 180 degrees") {
  const double pi = 3.14159265358979323846;
  const Eigen::Vector3d axes[] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                  Eigen::Vector3d::UnitZ(), Eigen::Vector3d(1, -2, 0.5),
                                  Eigen::Vector3d(-0.3, 0.1, 0.9)};
  for (const auto& axis : axes)
    for (double angle : {pi, pi - 1e-9, pi - 1e-6, pi - 1e-3, pi + 1e-7, 0.0, 1e-8, 1.0, 2.5}) {
      CAPTURE(angle);
      const Eigen::Matrix3d R = rot(angle, axis);
      CHECK(rotation_error(R) < 1e-12);
      const Eigen::Vector4d q = quaternion_from_rotation(R);
      CHECK(q[0] >= 0);
      CHECK(std::abs(q.norm() - 1) < 1e-15);
    }
}

TEST_CASE("random rotations round-trip through the quaternion") {
  Rng rng(11);
  for (int i = 0; i < 10000; ++i) {
    Eigen::Vector4d q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
    CHECK(rotation_error(rotation_from_quaternion(q)) < 1e-12);
  }
}

TEST_CASE("the thesis formula loses precision near qw = 0 where Shepperd does not") {
  // 180° - 1e-7 about a skew axis: w ~ 5e-8; Eq. 4.3 takes sqrt of a difference of O(1) terms.
  const Eigen::Matrix3d R = rot(3.14159265358979323846 - 1e-7, Eigen::Vector3d(1, 1, 1));
  const Eigen::Vector4d thesis = quaternion_from_rotation_thesis(R);
  const Eigen::Vector4d ours = quaternion_from_rotation(R);
  CHECK(std::abs(ours[0] - std::cos((3.14159265358979323846 - 1e-7) / 2)) < 1e-15);
  CHECK(std::abs(thesis[0] - ours[0]) > 1e-9);
}

TEST_CASE("the quaternion of a rotation is within a few ulps of the exact one at every angle") {
  // The exact quaternion of angle t about a unit axis is (cos t/2, sin t/2 axis). Shepperd's
  // method divides by the largest component, so its error stays at a few ulps. Half of
  // the rotations lie between 170 and 176.4 degrees, where qw (0.016 to 0.09) is small but
  // not tiny: dividing by qw there (instead of by the largest component) costs ~100 ulps.
  const double pi = 3.14159265358979323846;
  Rng rng(29);
  double worst = 0, worst_angle = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d axis =
        Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
    const double angle = (i % 2 ? rng.uniform(170.0, 176.4) : rng.uniform(0.0, 180.0)) * pi / 180;
    Eigen::Vector4d exact;
    exact << std::cos(angle / 2), std::sin(angle / 2) * axis;
    const double error = (quaternion_from_rotation(rot(angle, axis)) - exact).cwiseAbs().maxCoeff();
    if (error > worst) worst = error, worst_angle = angle;
  }
  CAPTURE(worst_angle * 180 / pi);
  CHECK(worst < 2e-15);
}

TEST_CASE("normalize_pose_quaternion makes unit quaternions with qw >= 0") {
  double p[7] = {1, 2, 3, -0.5, 0.5, 0.5, -0.5};
  normalize_pose_quaternion(p);
  CHECK(p[3] == doctest::Approx(0.5));
  CHECK(p[6] == doctest::Approx(0.5));
  double c[7] = {0, 0, 0, 1.5, 0.0, 0.0, 0.0};
  normalize_pose_quaternion(c, true);  // the thesis clip: 1.5 → 1
  CHECK(c[3] == 1.0);
}
