// Identification on chains read from URDF, and the calibrated URDF written back.
#include <doctest/doctest.h>
#include <tinyxml2.h>

#include <cmath>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include "alcal/io/urdf_robot.hpp"
#include "alcal/kinematics/dh_identification.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/kinematics/true_robot.hpp"
#include "test_support.hpp"

using namespace alcal;

namespace {

Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R) {
  const Eigen::Vector3d w(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  const double s = 0.5 * w.norm(), c = 0.5 * (R.trace() - 1);
  return s > 0 ? Eigen::Vector3d(std::atan2(s, c) / s * 0.5 * w) : Eigen::Vector3d::Zero();
}

// Largest FK difference on fresh configurations: position [mm], rotation [rad].
std::pair<double, double> serial_pose_gap(const SerialChain& a, const SerialChain& b,
                                          std::uint64_t seed) {
  Rng rng(seed);
  const Eigen::MatrixXd Q = sample_configurations(a, 500, rng);
  double p = 0, r = 0;
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    const Pose A = a.forward(Q.col(n).data()), B = b.forward(Q.col(n).data());
    p = std::max(p, (A.t - B.t).norm());
    r = std::max(r, rotation_vector(A.R.transpose() * B.R).norm());
  }
  return {p, r};
}

UrdfRobot panda() {
  return load_urdf(test::data_path("franka_panda.urdf"), {"panda_link0", "panda_hand_tcp"});
}

const PerturbationSigmas kSigmas{.a_mm = 1, .d_mm = 1, .alpha_deg = 0.5, .offset_deg = 0.5};

}  // namespace

TEST_CASE("the origin-link pose Jacobian matches central differences of the local origin change") {
  const UrdfRobot robot =
      load_urdf(test::data_path("franka_panda.urdf"), {"panda_link0", "panda_leftfinger"});
  const auto params = identified_parameters(robot.chain, {});
  CHECK(params.size() ==
        8 * 7);  // 8 joints (one prismatic), 7 each; no fixed joint after the finger
  Rng rng(4);
  const Eigen::MatrixXd Q = sample_configurations(robot.chain, 4, rng);
  const double h = 1e-6;
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    const Eigen::MatrixXd J = pose_jacobian(robot.chain, Q.col(n).data(), params);
    for (std::size_t c = 0; c < params.size(); ++c) {
      auto shifted = [&](double delta) {
        std::vector<ChainLink> links = robot.chain.links();
        ChainLink& l = links[std::size_t(params[c].link)];
        const int k = params[c].kind;
        if (k == 3) {
          l.offset += delta;
        } else {
          Pose d;
          if (k < kOriginRotationX)
            d.t[k - kOriginTranslationX] = delta;
          else
            d.R = Eigen::AngleAxisd(delta, Eigen::Vector3d::Unit(k - kOriginRotationX))
                      .toRotationMatrix();
          l.origin = l.origin.compose(d);
        }
        return SerialChain(links).forward(Q.col(n).data());
      };
      const Pose plus = shifted(h), minus = shifted(-h);
      const Eigen::Vector3d dp = (plus.t - minus.t) / (2 * h);
      const Eigen::Vector3d dw = rotation_vector(plus.R * minus.R.transpose()) / (2 * h);
      CAPTURE(c);
      CHECK((dp - J.col(Eigen::Index(c)).head<3>()).norm() <= 1e-6 * std::max(1.0, dp.norm()));
      CHECK((dw - J.col(Eigen::Index(c)).tail<3>()).norm() <= 1e-6);
    }
  }
}

TEST_CASE(
    "identification recovers a perturbed URDF robot from noise-free poses to 1e-9 mm; rank 4R + "
    "6") {
  const UrdfRobot robot = panda();
  Rng rng(12);
  const SerialChain truth = perturb(robot.chain, kSigmas, rng);
  const Eigen::MatrixXd Q = sample_configurations(robot.chain, 150, rng);
  const Eigen::MatrixXd Y = measure_batch(truth, Q, {}, rng);
  const auto before = serial_pose_gap(robot.chain, truth, 5);
  IdentificationOptions o;
  o.max_iterations = 100;
  const IdentificationResult r = identify_dh(robot.chain, Q, Y, o);
  const auto after = serial_pose_gap(r.chain, truth, 5);
  MESSAGE("rank " << r.rank << " of " << r.parameters << ", " << r.iterations
                  << " iterations; max error " << before.first << " mm -> " << after.first
                  << " mm, " << after.second << " rad");
  CHECK(before.first > 1.0);
  CHECK(after.first <= 1e-9);
  CHECK(after.second <= 1e-12);
  // Everett & Hollerbach: a revolute joint adds 4 independent parameters, plus 6 for the
  // base and tool; 7 joints → 34 of the 55 (7 × 7 + 6).
  CHECK(r.parameters == 55);
  CHECK(r.rank == 34);
}

TEST_CASE(
    "the calibrated URDF reads back to the identified chain, KDL agrees, nothing else changed") {
  const UrdfRobot robot = panda();
  Rng rng(13);
  const SerialChain truth = perturb(robot.chain, kSigmas, rng);
  const Eigen::MatrixXd Q = sample_configurations(robot.chain, 100, rng);
  const IdentificationResult r = identify_dh(robot.chain, Q, measure_batch(truth, Q, {}, rng));
  const std::string written = urdf_with_chain(robot, r.chain);
  const UrdfRobot back = parse_urdf(written, "identified.urdf", {"panda_link0", "panda_hand_tcp"});
  const auto gap = serial_pose_gap(back.chain, r.chain, 6);
  CHECK(gap.first <= 1e-9);
  CHECK(gap.second <= 1e-12);
  CHECK(back.chain.lower() == robot.chain.lower());
  CHECK(back.chain.upper() == robot.chain.upper());

  // KDL builds its chain from the written file and agrees with the identified model.
  KDL::Tree tree;
  REQUIRE(kdl_parser::treeFromString(written, tree));
  KDL::Chain k;
  REQUIRE(tree.getChain("panda_link0", "panda_hand_tcp", k));
  KDL::ChainFkSolverPos_recursive solver(k);
  Rng qrng(14);
  const Eigen::MatrixXd T = sample_configurations(robot.chain, 500, qrng);
  double max_mm = 0, max_rad = 0;
  for (Eigen::Index c = 0; c < T.cols(); ++c) {
    KDL::JntArray q(k.getNrOfJoints());
    for (int j = 0; j < 7; ++j) q(j) = T(j, c);
    KDL::Frame f;
    REQUIRE(solver.JntToCart(q, f) >= 0);
    const Pose P = r.chain.forward(T.col(c).data());
    Eigen::Matrix3d R;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) R(a, b) = f.M(a, b);
    max_mm = std::max(max_mm, (1000 * Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z()) - P.t).norm());
    max_rad = std::max(max_rad, rotation_vector(R.transpose() * P.R).norm());
  }
  CHECK(max_mm <= 1e-9);
  CHECK(max_rad <= 1e-12);

  // Without the rewritten <origin> elements the two documents are the same.
  auto without_path_origins = [&](const std::string& xml) {
    tinyxml2::XMLDocument doc;
    REQUIRE(doc.Parse(xml.c_str()) == tinyxml2::XML_SUCCESS);
    for (auto* j = doc.FirstChildElement("robot")->FirstChildElement("joint"); j;
         j = j->NextSiblingElement("joint"))
      for (const auto& names : robot.joints)
        if (names.back() == j->Attribute("name")) j->DeleteChild(j->FirstChildElement("origin"));
    tinyxml2::XMLPrinter p;
    doc.Print(&p);
    return std::string(p.CStr());
  };
  CHECK(without_path_origins(written) == without_path_origins(robot.xml));
  CHECK(written.find("<mass value=\"0.73\"/>") != std::string::npos);
}
