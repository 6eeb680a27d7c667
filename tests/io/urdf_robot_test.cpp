#include "alcal/io/urdf_robot.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include "alcal/core/error.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "test_support.hpp"

using namespace alcal;

namespace {

// Rotation angle between two rotation matrices, accurate for tiny angles (from the skew
// part, not from acos of the trace).
double angle_between(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  const Eigen::Matrix3d D = A.transpose() * B;
  const Eigen::Vector3d w(D(2, 1) - D(1, 2), D(0, 2) - D(2, 0), D(1, 0) - D(0, 1));
  const double s = 0.5 * w.norm(), c = 0.5 * (D.trace() - 1);
  return std::atan2(s, c);
}

Pose from_kdl(const KDL::Frame& f) {
  Pose p;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) p.R(r, c) = f.M(r, c);
    p.t[r] = 1000 * f.p[r];  // m → mm
  }
  return p;
}

KDL::Chain kdl_chain_from(const std::string& xml, const std::string& base, const std::string& tip) {
  KDL::Tree tree;
  REQUIRE(kdl_parser::treeFromString(xml, tree));
  KDL::Chain chain;
  REQUIRE(tree.getChain(base, tip, chain));
  return chain;
}

struct Distance {
  double position_mm = 0, rotation_rad = 0;
  void add(const Pose& a, const Pose& b) {
    position_mm = std::max(position_mm, (a.t - b.t).norm());
    rotation_rad = std::max(rotation_rad, angle_between(a.R, b.R));
  }
};

// Our chain against KDL's chain of the same file on n random configurations: the end
// effector, and every frame (the child link of each chain link's last joint).
Distance compare_with_kdl(const UrdfRobot& robot, int n, Distance* frames = nullptr) {
  const KDL::Chain k = kdl_chain_from(robot.xml, robot.base_link, robot.tip_link);
  REQUIRE(int(k.getNrOfJoints()) == robot.chain.dof());
  // KDL segment index of each chain link's frame: one segment per joint on the path.
  std::vector<int> segment;
  int count = 0;
  for (const auto& js : robot.joints) segment.push_back(count += int(js.size()));
  REQUIRE(count == int(k.getNrOfSegments()));
  KDL::ChainFkSolverPos_recursive solver(k);
  Rng rng(2026);
  const Eigen::MatrixXd Q = sample_configurations(robot.chain, n, rng);
  FkWorkspace ws(robot.chain);
  Distance d;
  for (int c = 0; c < n; ++c) {
    KDL::JntArray q(k.getNrOfJoints());
    for (int j = 0; j < robot.chain.dof(); ++j) {
      const bool prismatic = robot.chain.links()[std::size_t(robot.chain.active_link(j))].prismatic;
      q(j) = prismatic ? Q(j, c) / 1000 : Q(j, c);  // our prismatic values are in mm
    }
    KDL::Frame f;
    REQUIRE(solver.JntToCart(q, f) >= 0);
    d.add(robot.chain.forward(Q.col(c).data()), from_kdl(f));
    if (frames) {
      robot.chain.forward_frames(Q.col(c).data(), ws);
      for (std::size_t s = 0; s < segment.size(); ++s) {
        REQUIRE(solver.JntToCart(q, f, segment[s]) >= 0);
        frames->add(ws.frames[s + 1], from_kdl(f));
      }
    }
  }
  return d;
}

UrdfRobot icub_urdf() {
  return load_urdf(test::data_path("icub_right_arm.urdf"), {"root_link", "r_hand"});
}
UrdfRobot panda_urdf(const std::string& tip = "panda_hand_tcp") {
  return load_urdf(test::data_path("franka_panda.urdf"), {"panda_link0", tip});
}

// The error parse_urdf throws for `xml`.
std::string urdf_error(const std::string& xml, const UrdfOptions& o) {
  try {
    parse_urdf(xml, "arm.urdf", o);
  } catch (const ConfigError& e) {
    return e.what();
  }
  FAIL("parse_urdf accepted a bad file");
  return "";
}

std::string two_joint_urdf(const std::string& joint2, const std::string& extra = "") {
  return R"(<robot name="r">
  <link name="a"/><link name="b"/><link name="c"/>)" +
         extra + R"(
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0.1 0 0.2" rpy="0.1 0.2 0.3"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  )" + joint2 +
         "\n</robot>\n";
}

}  // namespace

TEST_CASE(
    "the iCub arm as URDF agrees with KDL (kdl_parser, same file) on 2000 configurations, every "
    "frame") {
  const UrdfRobot robot = icub_urdf();
  CHECK(robot.chain.dof() == 7);
  CHECK(robot.chain.num_links() ==
        8);  // torso folded into the first origin; the hand frame a tool link
  Distance frames;
  const Distance d = compare_with_kdl(robot, 2000, &frames);
  CHECK(d.position_mm <= 1e-9);
  CHECK(d.rotation_rad <= 1e-12);
  CHECK(frames.position_mm <= 1e-9);
  CHECK(frames.rotation_rad <= 1e-12);
}

TEST_CASE("the iCub arm as URDF has the DH chain's FK and limits") {
  const UrdfRobot robot = icub_urdf();
  const DhChain dh = default_robot();
  CHECK((robot.chain.lower() - dh.lower()).cwiseAbs().maxCoeff() < 1e-15);
  CHECK((robot.chain.upper() - dh.upper()).cwiseAbs().maxCoeff() < 1e-15);
  Rng rng(8);
  const Eigen::MatrixXd Q = sample_configurations(dh, 2000, rng);
  Distance d;
  for (Eigen::Index c = 0; c < Q.cols(); ++c)
    d.add(robot.chain.forward(Q.col(c).data()), dh.forward(Q.col(c).data()));
  CHECK(d.position_mm <= 1e-9);
  CHECK(d.rotation_rad <= 1e-12);
}

TEST_CASE(
    "the Franka Panda URDF (rpy origins, hand at 45 degrees) agrees with KDL on 2000 "
    "configurations") {
  const UrdfRobot robot = panda_urdf();
  CHECK(robot.chain.dof() == 7);
  CHECK(robot.chain.name() == "franka_panda");
  CHECK(robot.joints.back() ==
        std::vector<std::string>{"panda_joint8", "panda_hand_joint", "panda_hand_tcp_joint"});
  Distance frames;
  const Distance d = compare_with_kdl(robot, 2000, &frames);
  CHECK(d.position_mm <= 1e-9);
  CHECK(d.rotation_rad <= 1e-12);
  CHECK(frames.position_mm <= 1e-9);
  CHECK(frames.rotation_rad <= 1e-12);
  CHECK(robot.chain.lower()[3] == doctest::Approx(-3.0718));
}

TEST_CASE("the UR5e URDF agrees with KDL and puts the flange where UR's DH table does at zero") {
  const UrdfRobot robot = load_urdf(test::data_path("ur5e.urdf"), {});
  CHECK(robot.chain.dof() == 6);
  const Distance d = compare_with_kdl(robot, 2000);
  CHECK(d.position_mm <= 1e-9);
  CHECK(d.rotation_rad <= 1e-12);
  // UR's zero pose from its published table: x = a2 + a3, y = -(d4 + d6), z = d1 - d5.
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(6);
  const Pose p = robot.chain.forward(zero.data());
  CHECK((p.t - Eigen::Vector3d(-425 - 392.2, -(133.3 + 99.6), 162.5 - 99.7)).norm() < 1e-9);
}

TEST_CASE("a prismatic joint along y (the Panda's finger) agrees with KDL; its values are mm") {
  const UrdfRobot robot = panda_urdf("panda_leftfinger");
  REQUIRE(robot.chain.dof() == 8);
  CHECK(robot.chain.upper()[7] == doctest::Approx(40));
  const Distance d = compare_with_kdl(robot, 2000);
  CHECK(d.position_mm <= 1e-9);
  CHECK(d.rotation_rad <= 1e-12);
}

TEST_CASE("a DH chain in origin form has the same FK") {
  for (const char* file : {"icub_right_arm.toml", "icub_right_arm_root.toml"}) {
    const DhChain dh = load_robot(test::data_path(file));
    const SerialChain g = origin_form(dh);
    CHECK_FALSE(g.all_dh());
    CHECK(g.dof() == dh.dof());
    Rng rng(9);
    const Eigen::MatrixXd Q = sample_configurations(dh, 500, rng);
    Distance d;
    for (Eigen::Index c = 0; c < Q.cols(); ++c)
      d.add(g.forward(Q.col(c).data()), dh.forward(Q.col(c).data()));
    CHECK(d.position_mm <= 1e-9);
    CHECK(d.rotation_rad <= 1e-12);
  }
}

TEST_CASE("continuous joints take the stated range; the tip defaults to the only leaf") {
  const std::string xml = two_joint_urdf(
      R"(<joint name="j2" type="continuous"><parent link="b"/><child link="c"/><axis xyz="1 0 0"/></joint>)");
  UrdfOptions o;
  o.continuous_min = -2, o.continuous_max = 2.5;
  const UrdfRobot r = parse_urdf(xml, "arm.urdf", o);
  CHECK(r.base_link == "a");
  CHECK(r.tip_link == "c");
  REQUIRE(r.chain.dof() == 2);
  CHECK(r.chain.lower()[1] == -2);
  CHECK(r.chain.upper()[1] == 2.5);
  CHECK(r.chain.num_links() == 2);  // no fixed joint after the last moving one: no tool link
}

TEST_CASE("bad URDF files: each error names the file, the element and the joint or link") {
  const std::string good2 =
      R"(<joint name="j2" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>)";
  const UrdfOptions ac{"a", "c"};
  auto contains = [](const std::string& msg, std::initializer_list<const char*> parts) {
    CAPTURE(msg);
    for (const char* p : parts) CHECK(msg.find(p) != std::string::npos);
  };
  contains(urdf_error("<robot name=\"r\">\n<link name=\"a\">\n</robot>", ac),
           {"arm.urdf:", "malformed XML"});
  contains(urdf_error(two_joint_urdf(good2), {"nope", "c"}), {"arm.urdf", "base link 'nope'"});
  contains(urdf_error(two_joint_urdf(good2), {"a", "nope"}), {"arm.urdf", "tip link 'nope'"});
  contains(urdf_error(two_joint_urdf(good2), {"c", "a"}),
           {"arm.urdf", "tip link 'a' is not below base link 'c'"});
  contains(urdf_error(two_joint_urdf(good2), {"b", "b"}), {"arm.urdf", "is the base link"});
  for (const char* type : {"floating", "planar"})
    contains(urdf_error(two_joint_urdf(std::string("<joint name=\"j2\" type=\"") + type +
                                       R"("><parent link="b"/><child link="c"/></joint>)"),
                        ac),
             {"arm.urdf:", "<joint name=\"j2\">", type, "on the path"});
  contains(urdf_error(two_joint_urdf(
                          R"(<joint name="j2" type="revolute"><parent link="b"/><child link="c"/>
    <axis xyz="0 1 0"/></joint>)"),
                      ac),
           {"arm.urdf:5:", "<joint name=\"j2\">", "<limit"});
  contains(urdf_error(two_joint_urdf(
                          R"(<joint name="j2" type="revolute"><parent link="b"/><child link="c"/>
    <axis xyz="0 1 0"/><limit upper="1" effort="1" velocity="1"/></joint>)"),
                      ac),
           {"arm.urdf:6:", "<joint name=\"j2\"> <limit>", "'lower'"});
  contains(urdf_error(two_joint_urdf(
                          R"(<joint name="j2" type="revolute"><parent link="b"/><child link="c"/>
    <axis xyz="0 1 0"/><limit lower="2" upper="1" effort="1" velocity="1"/></joint>)"),
                      ac),
           {"arm.urdf:5:", "<joint name=\"j2\"> <limit>", "lower 2", "> upper 1"});
  // A loop: c is also the parent of b (urdfdom or our walk must refuse it).
  const std::string loop = two_joint_urdf(good2, R"(
  <joint name="j3" type="fixed"><parent link="c"/><child link="b"/></joint>)");
  contains(urdf_error(loop, ac), {"arm.urdf"});
  for (const char* bad :
       {R"(<origin xyz="nan 0 0"/>)", R"(<origin rpy="0 nan 0"/>)", R"(<axis xyz="nan 0 1"/>)"}) {
    const std::string msg = urdf_error(
        two_joint_urdf(
            std::string(R"(<joint name="j2" type="revolute"><parent link="b"/><child link="c"/>)") +
            bad + R"(<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>)"),
        ac);
    contains(msg, {"arm.urdf:5:", "<joint name=\"j2\">", "'nan' is not a finite number"});
  }
  contains(urdf_error(two_joint_urdf(
                          R"(<joint name="j2" type="revolute"><parent link="b"/><child link="c"/>
    <axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>)"),
                      ac),
           {"arm.urdf:5:", "<joint name=\"j2\"> <axis>", "zero"});
}
