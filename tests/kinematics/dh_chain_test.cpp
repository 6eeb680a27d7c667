#include <doctest/doctest.h>

#include <cmath>

#include "alcal/io/csv.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#ifdef ALCAL_HAVE_KDL  // not in cross builds (tools/cross-test): no KDL for the target
#include "kinematics/kdl_reference.hpp"
#endif
#include "alcal/core/units.hpp"
#include "test_support.hpp"

using namespace alcal;

namespace {

struct ChainDistance {
  double position_mm = 0, rotation = 0;  // rotation: 1 - |cos| of half the angle
};
ChainDistance max_chain_distance(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  ChainDistance d;
  for (Eigen::Index c = 0; c < A.cols(); ++c) {
    d.position_mm = std::max(d.position_mm, (A.col(c).head<3>() - B.col(c).head<3>()).norm());
    d.rotation =
        std::max(d.rotation, 1 - std::abs(A.col(c).tail<4>().dot(B.col(c).tail<4>().normalized())));
  }
  return d;
}

const char* const kStoredReference = "reference/icub_fk_kdl.csv";

#ifdef ALCAL_HAVE_KDL
void check_against_kdl(const DhChain& chain, int n) {
  Rng rng(2024);
  const Eigen::MatrixXd Q = sample_configurations(chain, n, rng);
  Eigen::MatrixXd K;
  REQUIRE(test::kdl_poses(chain, Q, K));
  const ChainDistance d = max_chain_distance(chain.forward_batch(Q, 2), K);
  CHECK(d.position_mm <= 1e-9);
  CHECK(d.rotation <= 1e-12);
}
#endif
}  // namespace

#ifdef ALCAL_HAVE_KDL
TEST_CASE("iCub FK agrees with orocos-kdl on 2000 random configurations") {
  check_against_kdl(load_robot(test::data_path("icub_right_arm.toml")), 2000);
}

TEST_CASE("iCub root-frame FK agrees with orocos-kdl on 2000 random configurations") {
  check_against_kdl(load_robot(test::data_path("icub_right_arm_root.toml")), 2000);
}
#endif

// The stored poses carry KDL's reference to the builds without KDL (ARM under QEMU).
TEST_CASE("iCub FK equals orocos-kdl's poses stored in data/reference/icub_fk_kdl.csv") {
  const DhChain robot = load_robot(test::data_path("icub_right_arm.toml"));
  const Dataset d =
      read_dataset(test::data_path(kStoredReference), robot, {.require_labels = true});
  REQUIRE(d.size() == 200);
  const ChainDistance e = max_chain_distance(robot.forward_batch(d.Q), d.Y);
  CHECK(e.position_mm <= 1e-9);
  CHECK(e.rotation <= 1e-12);
}

#ifdef ALCAL_HAVE_KDL
TEST_CASE(
    "the poses stored in data/reference/icub_fk_kdl.csv are orocos-kdl's "
    "(tools/make-fk-reference)") {
  const DhChain robot = load_robot(test::data_path("icub_right_arm.toml"));
  const Dataset d =
      read_dataset(test::data_path(kStoredReference), robot, {.require_labels = true});
  Eigen::MatrixXd K;
  REQUIRE(test::kdl_poses(robot, d.Q, K));
  // The file keeps the angles in degrees: read back, they differ from KDL's inputs in
  // the last bits.
  const ChainDistance e = max_chain_distance(K, d.Y);
  CHECK(e.position_mm <= 1e-10);
  CHECK(e.rotation <= 1e-14);
}
#endif

TEST_CASE("embedded default robot equals data/icub_right_arm.toml") {
  const DhChain a = default_robot(), b = load_robot(test::data_path("icub_right_arm.toml"));
  REQUIRE(a.dof() == 7);
  REQUIRE(a.num_links() == 10);
  const double q[7] = {0.1, 0.5, 0.2, 1.0, -0.3, -0.5, 0.2};
  CHECK(a.forward(q).t == b.forward(q).t);
}

TEST_CASE("a single revolute link is a point on a circle") {
  DhLink l;
  l.a = 100;
  l.d = 20;
  l.min = -kPi, l.max = kPi;
  const DhChain c({l});
  for (double q : {0.0, 0.3, -2.0, 3.0}) {
    const Pose T = c.forward(&q);
    CHECK(T.t.x() == doctest::Approx(100 * std::cos(q)).epsilon(1e-14));
    CHECK(T.t.y() == doctest::Approx(100 * std::sin(q)).epsilon(1e-14));
    CHECK(T.t.z() == doctest::Approx(20));
    CHECK(std::abs(T.R(0, 0) - std::cos(q)) < 1e-15);
  }
}

TEST_CASE("a planar two-link arm matches the closed form") {
  DhLink l1, l2;
  l1.a = 300, l2.a = 200;
  l1.min = l2.min = -kPi;
  l1.max = l2.max = kPi;
  const DhChain c({l1, l2});
  Rng rng(3);
  for (int i = 0; i < 100; ++i) {
    const double q[2] = {rng.uniform(-kPi, kPi), rng.uniform(-kPi, kPi)};
    const Pose T = c.forward(q);
    CHECK(std::abs(T.t.x() - (300 * std::cos(q[0]) + 200 * std::cos(q[0] + q[1]))) < 1e-10);
    CHECK(std::abs(T.t.y() - (300 * std::sin(q[0]) + 200 * std::sin(q[0] + q[1]))) < 1e-10);
    CHECK(std::abs(std::atan2(T.R(1, 0), T.R(0, 0)) - std::remainder(q[0] + q[1], 2 * kPi)) <
          1e-12);
  }
}

TEST_CASE("forward_frames ends at the end-effector pose and starts at the base") {
  const DhChain c = load_robot(test::data_path("icub_right_arm_root.toml"));
  FkWorkspace ws(c);
  const double q[7] = {-0.3, 1.2, 0.4, 1.0, 0.2, -0.7, 0.1};
  c.forward_frames(q, ws);
  CHECK(ws.frames.front().R == c.base().R);
  CHECK((ws.frames.back().t - c.forward(q).t).norm() < 1e-12);
}

TEST_CASE("batched FK gives the same bytes for 1 and 2 threads") {
  const DhChain c = default_robot();
  Rng rng(5);
  const Eigen::MatrixXd Q = sample_configurations(c, 999, rng);
  CHECK(c.forward_batch(Q, 1) == c.forward_batch(Q, 2));
}
