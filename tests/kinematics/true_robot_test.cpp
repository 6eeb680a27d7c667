#include "alcal/kinematics/true_robot.hpp"

#include <doctest/doctest.h>

#include <cmath>

#include "alcal/core/error.hpp"
#include "alcal/core/units.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/dh_identification.hpp"
#include "alcal/kinematics/sampling.hpp"

using namespace alcal;

namespace {

NonGeometricErrors only_compliance() {
  NonGeometricErrors e;
  e.compliance_deg_per_nm = 0.2;
  e.gravity = {-9.81, 0, 0};
  return e;
}

// Rms position residual [mm] after identifying the DH parameters from noise-free poses.
double identification_residual(const TrueRobot& truth, const DhChain& nominal) {
  Rng rng(3);
  const Eigen::MatrixXd Q = sample_configurations(nominal, 150, rng);
  IdentificationOptions o;
  o.include_fixed_links = true;
  return identify_dh(nominal, Q, truth.poses(Q), o).rms_position_mm;
}
}  // namespace

TEST_CASE("a true robot without non-geometric errors is its DH chain") {
  const DhChain robot = default_robot();
  Rng rng(1);
  const Eigen::MatrixXd Q = sample_configurations(robot, 50, rng);
  CHECK(TrueRobot(robot).poses(Q) == robot.forward_batch(Q));
}

TEST_CASE("load torques are the derivative of the gravity potential (finite differences)") {
  const DhChain robot = default_robot();
  NonGeometricErrors e = only_compliance();
  e.link_mass_kg = {0, 0, 0, 1.1, 0.2, 0.9, 0.4, 0.3, 0.15, 0.05};
  const TrueRobot truth(robot, e, Rng(2));
  // Work of gravity: W(q) = sum_k m_k g · p_k(q); the load torque on joint j is dW/dq_j.
  auto work = [&](const Eigen::VectorXd& q) {
    FkWorkspace ws(robot);
    robot.forward_frames(q.data(), ws);
    double w = 0;
    for (int k = 0; k < robot.num_links(); ++k)
      w += e.link_mass_kg[std::size_t(k)] * e.gravity.dot(ws.frames[std::size_t(k + 1)].t * 1e-3);
    return w;
  };
  Rng rng(4);
  const Eigen::MatrixXd Q = sample_configurations(robot, 20, rng);
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    const Eigen::VectorXd q = Q.col(n), tau = truth.load_torques(q.data());
    for (int j = 0; j < robot.dof(); ++j) {
      Eigen::VectorXd qp = q, qm = q;
      qp[j] += 1e-6;
      qm[j] -= 1e-6;
      CHECK(tau[j] == doctest::Approx((work(qp) - work(qm)) / 2e-6).epsilon(1e-6).scale(1.0));
    }
  }
}

TEST_CASE("compliance deflects each joint by c times its load torque") {
  const DhChain robot = default_robot();
  const NonGeometricErrors e = only_compliance();
  const TrueRobot truth(robot, e, Rng(2));
  const ArmState state = truth.start_state();
  Rng rng(5);
  const Eigen::MatrixXd Q = sample_configurations(robot, 10, rng);
  double largest = 0;
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    const Eigen::VectorXd q = Q.col(n);
    const Eigen::VectorXd deflection = truth.actual_angles(q.data(), state) - q;
    CHECK((deflection - e.compliance_deg_per_nm * kDeg * truth.load_torques(q.data())).norm() <
          1e-15);
    largest = std::max(largest, deflection.cwiseAbs().maxCoeff());
  }
  CHECK(largest > 0.05 * kDeg);  // the default masses load the shoulder noticeably
}

TEST_CASE("encoder errors are periodic in each joint and bounded by their harmonics") {
  const DhChain robot = default_robot();
  NonGeometricErrors e;
  e.encoder_deg = 0.1;
  const TrueRobot truth(robot, e, Rng(6));
  const ArmState state = truth.start_state();
  Rng rng(7);
  const Eigen::MatrixXd Q = sample_configurations(robot, 20, rng);
  double largest = 0;
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    const Eigen::VectorXd q = Q.col(n), shifted = q.array() + 2 * 3.14159265358979323846;
    const Eigen::VectorXd err = truth.actual_angles(q.data(), state) - q;
    CHECK((truth.actual_angles(shifted.data(), state) - shifted - err).norm() < 1e-12);
    largest = std::max(largest, err.cwiseAbs().maxCoeff());
  }
  CHECK(largest > 0.01 * kDeg);
  CHECK(largest < 6 * 0.1 * kDeg * (1 + 0.5 + 1.0 / 3));  // |A_jh| <= 6 sigma / h in practice
}

TEST_CASE("backlash: the same command reached from below and from above differs by the dead band") {
  const DhChain robot = default_robot();
  NonGeometricErrors e;
  e.backlash_deg = 0.2;
  const TrueRobot truth(robot, e, Rng(8));
  const Eigen::VectorXd mid = (robot.lower() + robot.upper()) / 2;
  ArmState from_below = truth.start_state(), from_above = truth.start_state();
  const Eigen::VectorXd low = mid.array() - 0.3, high = mid.array() + 0.3;
  truth.move_to(low.data(), from_below);
  truth.move_to(high.data(), from_above);
  const Pose a = truth.move_to(mid.data(), from_below), b = truth.move_to(mid.data(), from_above);
  const Eigen::VectorXd gap =
      truth.actual_angles(mid.data(), from_below) - truth.actual_angles(mid.data(), from_above);
  for (int j = 0; j < robot.dof(); ++j) {
    CHECK(gap[j] >= 0.5 * 0.2 * kDeg);
    CHECK(gap[j] <= 1.5 * 0.2 * kDeg);
  }
  CHECK((a.t - b.t).norm() > 0.1);  // [mm]: the measurement order matters
  // Not moving a joint keeps its last direction.
  ArmState s = from_below;
  truth.move_to(mid.data(), s);
  CHECK(s.direction == from_below.direction);
}

TEST_CASE("no DH table absorbs compliance or encoder errors; it absorbs a perturbation exactly") {
  const DhChain nominal = default_robot();
  PerturbationSigmas sigmas{1.0, 1.0, 0.5, 0.5};
  CHECK(identification_residual(make_true_robot(nominal, sigmas, {}, 11), nominal) < 1e-6);
  NonGeometricErrors compliant = only_compliance();
  CHECK(identification_residual(make_true_robot(nominal, sigmas, compliant, 11), nominal) > 0.05);
  NonGeometricErrors encoder;
  encoder.encoder_deg = 0.1;
  CHECK(identification_residual(make_true_robot(nominal, sigmas, encoder, 11), nominal) > 0.05);
}

TEST_CASE("make_true_robot is a function of its seed") {
  const DhChain nominal = default_robot();
  NonGeometricErrors e = only_compliance();
  e.encoder_deg = 0.05;
  e.backlash_deg = 0.05;
  Rng rng(9);
  const Eigen::MatrixXd Q = sample_configurations(nominal, 30, rng);
  const PerturbationSigmas s{0.5, 0.5, 0.2, 0.2};
  CHECK(make_true_robot(nominal, s, e, 3).poses(Q) == make_true_robot(nominal, s, e, 3).poses(Q));
  CHECK(make_true_robot(nominal, s, e, 3).poses(Q) != make_true_robot(nominal, s, e, 4).poses(Q));
}

TEST_CASE("non-geometric error settings are validated") {
  const DhChain nominal = default_robot();
  NonGeometricErrors e;
  e.link_mass_kg = {1.0, 2.0};
  CHECK_THROWS_WITH_AS(TrueRobot(nominal, e, Rng(1)),
                       "link_mass_kg has 2 values; the robot has 10 links", ConfigError);
  e = {};
  e.compliance_deg_per_nm = -1;
  CHECK_THROWS_AS(TrueRobot(nominal, e, Rng(1)), ConfigError);
  e = {};
  e.encoder_harmonics = 0;
  CHECK_THROWS_WITH_AS(TrueRobot(nominal, e, Rng(1)), "encoder_harmonics = 0; must be in [1, 16]",
                       ConfigError);
}
