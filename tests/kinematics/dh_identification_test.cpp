#include "alcal/kinematics/dh_identification.hpp"

#include <doctest/doctest.h>

#include <cmath>

#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/kinematics/true_robot.hpp"
#include "rotation_support.hpp"

using namespace alcal;

namespace {
using alcal::test::rotation_log;

// Largest FK difference between two chains on fresh configurations: position [mm], rotation [rad].
std::pair<double, double> pose_gap(const DhChain& a, const DhChain& b, std::uint64_t seed) {
  Rng rng(seed);
  const Eigen::MatrixXd Q = sample_configurations(a, 300, rng);
  double p = 0, r = 0;
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    const Pose A = a.forward(Q.col(n).data()), B = b.forward(Q.col(n).data());
    p = std::max(p, (A.t - B.t).norm());
    r = std::max(r, rotation_log(A.R * B.R.transpose()).norm());
  }
  return {p, r};
}
}  // namespace

TEST_CASE("the analytic DH pose Jacobian matches central differences") {
  const DhChain robot = load_robot(ALCAL_DATA_DIR "/icub_right_arm_root.toml");
  IdentificationOptions o;
  o.include_fixed_links = true;
  const auto params = identified_parameters(robot, o);
  Rng rng(8);
  const Eigen::MatrixXd Q = sample_configurations(robot, 5, rng);
  const double h = 1e-6;
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    const Eigen::MatrixXd J = pose_jacobian(robot, Q.col(n).data(), params);
    for (std::size_t c = 0; c < params.size(); ++c) {
      auto shifted = [&](double delta) {
        std::vector<DhLink> links = robot.links();
        DhLink& l = links[std::size_t(params[c].link)];
        double* field[4] = {&l.a, &l.d, &l.alpha, &l.offset};
        *field[params[c].kind] += delta;
        return DhChain(links, robot.base()).forward(Q.col(n).data());
      };
      const Pose plus = shifted(h), minus = shifted(-h);
      const Eigen::Vector3d dp = (plus.t - minus.t) / (2 * h);
      const Eigen::Vector3d dw = rotation_log(plus.R * minus.R.transpose()) / (2 * h);
      CAPTURE(c);
      CHECK((dp - J.col(Eigen::Index(c)).head<3>()).norm() <= 1e-6 * std::max(1.0, dp.norm()));
      CHECK((dw - J.col(Eigen::Index(c)).tail<3>()).norm() <= 1e-6);
    }
  }
}

TEST_CASE("DH identification recovers a perturbed robot exactly from noise-free poses") {
  const DhChain nominal = default_robot();
  Rng rng(3);
  const DhChain truth =
      perturb(nominal, {.a_mm = 1, .d_mm = 1, .alpha_deg = 0.5, .offset_deg = 0.5}, rng);
  const Eigen::MatrixXd Q = sample_configurations(nominal, 100, rng);
  const Eigen::MatrixXd Y = measure_batch(truth, Q, {}, rng);
  const auto before = pose_gap(nominal, truth, 11);
  IdentificationOptions o;
  o.include_fixed_links = true;  // the true robot's torso links are perturbed too
  const IdentificationResult r = identify_dh(nominal, Q, Y, o);
  const auto after = pose_gap(r.chain, truth, 11);
  MESSAGE("rank " << r.rank << " of " << r.parameters << ", " << r.iterations
                  << " iterations; max error " << before.first << " mm -> " << after.first
                  << " mm");
  CHECK(before.first > 1.0);
  CHECK(after.first < 1e-6);
  CHECK(after.second < 1e-9);
  CHECK(r.rank < r.parameters);  // some combinations are not identifiable (reported, not forced)
  CHECK(r.rms_position_mm < 1e-6);
}

TEST_CASE("with measurement noise the identified robot improves as the number of poses grows") {
  const DhChain nominal = default_robot();
  Rng rng(5);
  const DhChain truth =
      perturb(nominal, {.a_mm = 1, .d_mm = 1, .alpha_deg = 0.5, .offset_deg = 0.5}, rng);
  const MeasurementNoise noise{0.5, 0.05};
  double previous = 1e9;
  for (Eigen::Index n : {15, 60, 240}) {
    Rng r(100 + std::uint64_t(n));
    const Eigen::MatrixXd Q = sample_configurations(nominal, n, r);
    const Eigen::MatrixXd Y = measure_batch(truth, Q, noise, r);
    IdentificationOptions o;
    o.include_fixed_links = true;
    const double gap = pose_gap(identify_dh(nominal, Q, Y, o).chain, truth, 12).first;
    CAPTURE(n);
    CHECK(gap < previous);
    previous = gap;
  }
  CHECK(previous < 0.5);
}
