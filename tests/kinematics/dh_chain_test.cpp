#include <cmath>

#include <doctest/doctest.h>
#ifdef ALCAL_HAVE_KDL  // not in cross builds (tools/cross-test): no KDL for the target
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#endif

#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "test_support.hpp"

using namespace alcal;

namespace {
constexpr double kPi = 3.14159265358979323846;

#ifdef ALCAL_HAVE_KDL
// The same chain built independently from KDL's DH segments.
KDL::Chain kdl_chain(const DhChain& c) {
  KDL::Chain k;
  const Pose& B = c.base();
  k.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None),
                            KDL::Frame(KDL::Rotation(B.R(0, 0), B.R(0, 1), B.R(0, 2), B.R(1, 0), B.R(1, 1),
                                                     B.R(1, 2), B.R(2, 0), B.R(2, 1), B.R(2, 2)),
                                       KDL::Vector(B.t[0], B.t[1], B.t[2]))));
  for (const DhLink& l : c.links()) {
    if (l.fixed)
      k.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None), KDL::Frame::DH(l.a, l.alpha, l.d, l.offset + l.fixed_value)));
    else
      k.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ), KDL::Frame::DH(l.a, l.alpha, l.d, l.offset)));
  }
  return k;
}

void check_against_kdl(const DhChain& chain, int n) {
  KDL::Chain k = kdl_chain(chain);
  KDL::ChainFkSolverPos_recursive solver(k);
  Rng rng(2024);
  const Eigen::MatrixXd Q = sample_configurations(chain, n, rng);
  const Eigen::MatrixXd Y = chain.forward_batch(Q, 2);
  double max_pos = 0, max_rot = 0;
  for (int c = 0; c < n; ++c) {
    KDL::JntArray q(chain.dof());
    for (int j = 0; j < chain.dof(); ++j) q(j) = Q(j, c);
    KDL::Frame f;
    REQUIRE(solver.JntToCart(q, f) >= 0);
    double x, y, z, w;
    f.M.GetQuaternion(x, y, z, w);
    Eigen::Vector4d qk(w, x, y, z);
    max_pos = std::max(max_pos, (Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z()) - Y.col(c).head<3>()).norm());
    max_rot = std::max(max_rot, 1 - std::abs(qk.normalized().dot(Y.col(c).tail<4>())));
  }
  CHECK(max_pos <= 1e-9);
  CHECK(max_rot <= 1e-12);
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
    CHECK(std::abs(std::atan2(T.R(1, 0), T.R(0, 0)) - std::remainder(q[0] + q[1], 2 * kPi)) < 1e-12);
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
