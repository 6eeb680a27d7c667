#include "alcal/select/jacobian_features.hpp"

#include <doctest/doctest.h>

#include <cmath>

#include "alcal/core/error.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/kinematics/true_robot.hpp"
#include "rotation_support.hpp"

using namespace alcal;

namespace {

using alcal::test::rotation_log;

// The chain with its identified parameters moved by B·x (x in the basis' coordinates).
DhChain moved(const DhChain& chain, const JacobianFeatures& jf, const Eigen::VectorXd& x) {
  const Eigen::VectorXd delta = jf.basis() * x;
  std::vector<DhLink> links = chain.links();
  for (std::size_t c = 0; c < jf.parameters().size(); ++c) {
    DhLink& l = links[std::size_t(jf.parameters()[c].link)];
    double* field[4] = {&l.a, &l.d, &l.alpha, &l.offset};
    *field[jf.parameters()[c].kind] += delta[Eigen::Index(c)];
  }
  return DhChain(links, chain.base());
}

}  // namespace

TEST_CASE("jacobian features equal central differences of the FK in the identifiable subspace") {
  const DhChain robot = default_robot();
  Rng rng(3);
  const Eigen::MatrixXd basis_q = sample_configurations(robot, 200, rng);
  JacobianFeatureOptions o;  // 0.1 mm, 0.05 deg
  const JacobianFeatures jf(robot, basis_q, o);
  // The iCub arm with its torso links: 40 DH parameters, 8 of them absorbed by others.
  CHECK(jf.parameters().size() == 40);
  CHECK(jf.rank() == 32);
  CHECK((jf.basis().transpose() * jf.basis() - Eigen::MatrixXd::Identity(32, 32)).norm() < 1e-10);
  const Eigen::MatrixXd Q = sample_configurations(robot, 4, rng);
  const BlockFeatures f = jf.features(Q);
  CHECK(f.rows_per_candidate == 6);
  CHECK(f.candidates() == 4);
  const double h = 1e-6;
  for (Eigen::Index n = 0; n < Q.cols(); ++n)
    for (Eigen::Index c = 0; c < jf.rank(); ++c) {
      const Eigen::VectorXd e = Eigen::VectorXd::Unit(jf.rank(), c);
      const Pose plus = moved(robot, jf, h * e).forward(Q.col(n).data());
      const Pose minus = moved(robot, jf, -h * e).forward(Q.col(n).data());
      const Eigen::Vector3d dp = (plus.t - minus.t) / (2 * h) / o.position_sigma_mm;
      const Eigen::Vector3d dw =
          rotation_log(plus.R * minus.R.transpose()) / (2 * h) / o.rotation_sigma_rad;
      CAPTURE(n);
      CAPTURE(c);
      CHECK((dp - f.block(n).col(c).head<3>()).norm() <= 1e-5 * std::max(1.0, dp.norm()));
      CHECK((dw - f.block(n).col(c).tail<3>()).norm() <= 1e-5 * std::max(1.0, dw.norm()));
    }
  // The directions left out move no pose to first order: the complement of B is
  // unidentifiable.
  const Eigen::MatrixXd complement =
      Eigen::MatrixXd::Identity(40, 40) - jf.basis() * jf.basis().transpose();
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    const Eigen::MatrixXd J = pose_jacobian(robot, Q.col(n).data(), jf.parameters());
    CHECK((J * complement).norm() < 1e-8 * J.norm());
    CHECK((J * jf.basis()).norm() == doctest::Approx(J.norm()).epsilon(1e-8));
  }
}

TEST_CASE("the linearized error prediction matches repeated noisy identifications") {
  // Noisy measurements of the nominal robot at fixed configurations, identified again
  // and again: the mean position error on test poses against the linearized prediction.
  const DhChain robot = default_robot();
  Rng rng(4);
  const Eigen::MatrixXd Qm = sample_configurations(robot, 80, rng);
  const Eigen::MatrixXd Qt = sample_configurations(robot, 200, rng);
  MeasurementNoise noise{0.1, 0.05};
  JacobianFeatureOptions o;
  const JacobianFeatures jf(robot, Qm, o);
  const LinearizedError predicted = predicted_position_error(jf, Qm, Qt);
  CHECK(predicted.mean_position_mm < predicted.rms_position_mm);
  IdentificationOptions io;
  io.include_fixed_links = true;
  io.orientation_weight = o.position_sigma_mm / o.rotation_sigma_rad;  // the noise-optimal weights
  const Eigen::MatrixXd Yt = robot.forward_batch(Qt);
  double measured = 0;
  const int trials = 12;
  for (int t = 0; t < trials; ++t) {
    Rng nr(100 + std::uint64_t(t));
    Eigen::MatrixXd Y(7, Qm.cols());
    for (Eigen::Index n = 0; n < Qm.cols(); ++n)
      Y.col(n) = measure(robot, Qm.col(n).data(), noise, nr);
    const DhChain est = identify_dh(robot, Qm, Y, io).chain;
    const Eigen::MatrixXd P = est.forward_batch(Qt);
    double e = 0;
    for (Eigen::Index n = 0; n < Qt.cols(); ++n)
      e += (P.col(n).head<3>() - Yt.col(n).head<3>()).norm();
    measured += e / double(Qt.cols()) / trials;
  }
  CAPTURE(measured);
  CAPTURE(predicted.mean_position_mm);
  // 12 trials of a mean over 200 correlated test poses: about ±10 %.
  CHECK(measured == doctest::Approx(predicted.mean_position_mm).epsilon(0.2));
}

TEST_CASE("jacobian features reject bad noise and sizes") {
  const DhChain robot = default_robot();
  Rng rng(1);
  const Eigen::MatrixXd Q = sample_configurations(robot, 3, rng);
  JacobianFeatureOptions o;
  o.position_sigma_mm = 0;
  CHECK_THROWS_WITH_AS(JacobianFeatures(robot, Q, o), doctest::Contains("position_sigma_mm"),
                       ConfigError);
  CHECK_THROWS_WITH_AS(JacobianFeatures(robot, Eigen::MatrixXd(3, 2)),
                       doctest::Contains("basis sample"), ConfigError);
}
