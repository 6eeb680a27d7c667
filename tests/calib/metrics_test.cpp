// The pose error metrics where they are easy to get wrong: a quaternion and its negative
// (the same rotation), and rotations near 180° (qw near 0, where a prediction's sign
// flips), checked against Eigen's angle-axis of R_truthᵀ·R_predicted.
#include "alcal/calib/metrics.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "alcal/core/rng.hpp"
#include "alcal/core/units.hpp"
#include "alcal/kinematics/pose.hpp"

using namespace alcal;

namespace {

Eigen::Vector3d random_axis(Rng& rng) {
  return Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
}

Eigen::MatrixXd pose_column(const Eigen::Vector3d& t, const Eigen::Vector4d& q) {
  Eigen::MatrixXd p(7, 1);
  p.col(0) << t, q;
  return p;
}

// The rotation angle between two rotations [rad], independent of quaternions' signs.
double reference_angle(const Eigen::Matrix3d& truth, const Eigen::Matrix3d& predicted) {
  return Eigen::AngleAxisd(truth.transpose() * predicted).angle();
}
}  // namespace

TEST_CASE("a quaternion and its negative are the same rotation: zero angular error") {
  Rng rng(3);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(rng.uniform(0, kPi), random_axis(rng)).toRotationMatrix();
    const Eigen::Vector4d q = quaternion_from_rotation(R);
    const Eigen::Vector3d t(rng.normal(), rng.normal(), rng.normal());
    const PoseErrors e = pose_errors(pose_column(t, -q), pose_column(t, q));
    CHECK(e.position_mm == 0);
    CHECK(e.angular_rad < 1e-7);
    CHECK(e.geodesic_deg < 1e-5);
  }
}

TEST_CASE("angular errors near 180 degrees match the angle between the rotation matrices") {
  Rng rng(5);
  int sign_flips = 0;
  for (int i = 0; i < 2000; ++i) {
    // A truth within 1° of a half turn and a prediction off by up to 2° about any axis:
    // about half the predicted quaternions come out with qw < 0 against qw >= 0.
    const Eigen::Matrix3d truth =
        Eigen::AngleAxisd(kPi - rng.uniform(0, kPi / 180), random_axis(rng)).toRotationMatrix();
    const Eigen::Matrix3d predicted =
        truth *
        Eigen::AngleAxisd(rng.uniform(0, 2 * kPi / 180), random_axis(rng)).toRotationMatrix();
    const Eigen::Vector4d qt = quaternion_from_rotation(truth);
    Eigen::Quaterniond raw(predicted);  // Eigen's own sign, not ours
    const Eigen::Vector4d qp(raw.w(), raw.x(), raw.y(), raw.z());
    sign_flips += qt.dot(qp) < 0;
    const double angle = reference_angle(truth, predicted);
    const PoseErrors e = pose_errors(pose_column(Eigen::Vector3d::Zero(), qp),
                                     pose_column(Eigen::Vector3d::Zero(), qt));
    CAPTURE(i);
    CHECK(e.geodesic_deg == doctest::Approx(angle * 180 / kPi).epsilon(1e-6));
    CHECK(e.angular_rad == doctest::Approx(angle / 2).epsilon(1e-6));
    CHECK(e.geodesic_deg <= 2.0 + 1e-9);
  }
  CHECK(sign_flips > 100);  // the case is exercised
}

TEST_CASE("the mean over poses weighs every pose once, with any mix of quaternion signs") {
  Rng rng(8);
  const int n = 50;
  Eigen::MatrixXd P(7, n), T(7, n);
  double position = 0, angle = 0;
  for (int c = 0; c < n; ++c) {
    const Eigen::Matrix3d truth =
        Eigen::AngleAxisd(rng.uniform(0, kPi), random_axis(rng)).toRotationMatrix();
    const Eigen::Matrix3d predicted =
        truth * Eigen::AngleAxisd(rng.uniform(0, 0.2), random_axis(rng)).toRotationMatrix();
    const Eigen::Vector3d t(rng.normal(), rng.normal(), rng.normal()),
        dt(rng.normal(), rng.normal(), rng.normal());
    const Eigen::Vector4d qp = quaternion_from_rotation(predicted) * (c % 2 ? -1.0 : 1.0);
    P.col(c) << t + dt, qp;
    T.col(c) << t, quaternion_from_rotation(truth);
    position += dt.norm();
    angle += reference_angle(truth, predicted);
  }
  const PoseErrors e = pose_errors(P, T);
  CHECK(e.position_mm == doctest::Approx(position / n).epsilon(1e-12));
  CHECK(e.geodesic_deg == doctest::Approx(angle / n * 180 / kPi).epsilon(1e-6));
}
