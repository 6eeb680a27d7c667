#include "alcal/kinematics/joint_errors.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <set>
#include <string>

#include "alcal/core/error.hpp"
#include "alcal/core/units.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/io/urdf_robot.hpp"
#include "alcal/kinematics/dh_identification.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/kinematics/true_robot.hpp"
#include "rotation_support.hpp"
#include "test_support.hpp"

using namespace alcal;

namespace {

using alcal::test::rotation_log;

template <class F>
std::string thrown_message(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

DhChain icub() { return load_robot(test::data_path("icub_right_arm.toml")); }
// The arms the cases run on: the iCub's DH table and, where URDF files can be read, the
// Panda's joint origins.
std::vector<DhChain> arms() {
  std::vector<DhChain> a{icub()};
#ifdef ALCAL_HAVE_URDF
  a.push_back(
      load_urdf(test::data_path("franka_panda.urdf"), {"panda_link0", "panda_hand_tcp"}).chain);
#endif
  return a;
}

// Link masses and first mass moments of an imagined arm, from a seed.
struct Inertials {
  std::vector<double> mass;             // [kg]
  std::vector<Eigen::Vector3d> moment;  // m c in the frame after the link [kg m]
};
Inertials draw_inertials(const DhChain& chain, std::uint64_t seed) {
  Rng rng(seed);
  Inertials in;
  for (int k = 0; k < chain.num_links(); ++k) {
    in.mass.push_back(rng.uniform(0.2, 2.0));
    in.moment.push_back(Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()) * 0.05);
  }
  return in;
}

// The joints' gravity torques the independent way: the derivative of the potential
// energy V(q) = -g · Σ_k (m_k p_k + R_k s_k), each link's pose from the FK of the chain
// cut after it, by a five-point central difference.
Eigen::VectorXd torques_from_potential(const DhChain& chain, const Inertials& in,
                                       const Eigen::VectorXd& q) {
  auto potential = [&](const Eigen::VectorXd& x) {
    double v = 0;
    for (int k = 0; k < chain.num_links(); ++k) {
      const std::vector<ChainLink> head(chain.links().begin(), chain.links().begin() + k + 1);
      bool any_active = false;
      for (const ChainLink& l : head) any_active |= !l.fixed;
      if (!any_active) continue;  // links before the first joint carry nothing that moves
      const Pose T = SerialChain(head, chain.base()).forward(x.data());
      v -= chain.gravity().dot(in.mass[std::size_t(k)] * T.t * 1e-3 +
                               T.R * in.moment[std::size_t(k)]);
    }
    return v;
  };
  Eigen::VectorXd tau(chain.dof());
  const double h = 1e-3;
  for (int j = 0; j < chain.dof(); ++j) {
    auto at = [&](double d) {
      Eigen::VectorXd x = q;
      x[j] += d;
      return potential(x);
    };
    tau[j] = -(-at(2 * h) + 8 * at(h) - 8 * at(-h) + at(-2 * h)) / (12 * h);
  }
  return tau;
}

// Lumped compliance values c_j·m_k and c_j·s_k for compliances c (one per joint).
std::shared_ptr<JointErrors> lumped(const DhChain& chain, const Inertials& in,
                                    const Eigen::VectorXd& c, int harmonics = 0) {
  auto e = std::make_shared<JointErrors>(
      zero_joint_errors(chain, {.compliance = ComplianceForm::Lumped, .harmonics = harmonics}));
  for (std::size_t p = 0; p < e->terms.size(); ++p) {
    const JointErrorTerm& t = e->terms[p];
    if (!t.compliance()) continue;
    const auto k = std::size_t(t.link);
    e->values[Eigen::Index(p)] = c[t.joint] * (t.moment < 0 ? in.mass[k] : in.moment[k][t.moment]);
  }
  return e;
}

}  // namespace

TEST_CASE("lumped compliance deflects each joint by its compliance times the gravity torque") {
  for (const DhChain& chain : arms()) {
    CAPTURE(chain.name());
    const Inertials in = draw_inertials(chain, 3);
    Eigen::VectorXd c(chain.dof());
    for (int j = 0; j < chain.dof(); ++j) c[j] = (0.01 + 0.02 * j) * kDeg;
    const DhChain compliant = chain.with_joint_errors(lumped(chain, in, c));
    Rng rng(5);
    const Eigen::MatrixXd Q = sample_configurations(chain, 20, rng);
    for (Eigen::Index n = 0; n < Q.cols(); ++n) {
      const Eigen::VectorXd q = Q.col(n);
      const Eigen::VectorXd tau = torques_from_potential(chain, in, q);
      const Eigen::VectorXd deflection = compliant.joint_angles(q.data()) - q;
      for (int j = 0; j < chain.dof(); ++j) {
        CAPTURE(j);
        CHECK(std::abs(deflection[j] - c[j] * tau[j]) <= 1e-9 * c[j] * tau.cwiseAbs().maxCoeff());
      }
    }
  }
}

TEST_CASE("the lumped model reproduces the simulator's compliance, written apart from it") {
  // The simulator's point masses sit at the end of each link: the lumped terms with those
  // masses and no moments.
  const DhChain chain = icub();
  NonGeometricErrors truth;
  truth.compliance_deg_per_nm = 0.1;
  truth.link_mass_kg = {0, 0, 0, 0.2, 0.2, 0.8, 0.2, 0.5, 0.1, 0.2};
  truth.gravity = chain.gravity();
  const TrueRobot robot(chain, truth, Rng(1));
  Inertials in;
  in.mass = truth.link_mass_kg;
  in.moment.assign(in.mass.size(), Eigen::Vector3d::Zero());
  const DhChain model = chain.with_joint_errors(lumped(
      chain, in, Eigen::VectorXd::Constant(chain.dof(), truth.compliance_deg_per_nm * kDeg)));
  Rng rng(2);
  const Eigen::MatrixXd Q = sample_configurations(chain, 50, rng);
  const ArmState state = robot.start_state();
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    const Eigen::VectorXd a = robot.actual_angles(Q.col(n).data(), state);
    const Eigen::VectorXd b = model.joint_angles(Q.col(n).data());
    CHECK((a - b).cwiseAbs().maxCoeff() <= 1e-12);
    CHECK((a - Q.col(n)).cwiseAbs().maxCoeff() >= 1e-3 * kDeg);  // the arm does deflect
  }
}

TEST_CASE("the Jacobian columns of joint error terms match central differences") {
  for (const DhChain& chain : arms()) {
    CAPTURE(chain.name());
    const Inertials in = draw_inertials(chain, 4);
    const auto errors = lumped(chain, in, Eigen::VectorXd::Constant(chain.dof(), 0.05 * kDeg), 2);
    Rng draw(9);
    for (Eigen::Index p = 0; p < errors->values.size(); ++p)
      if (!errors->terms[std::size_t(p)].compliance()) errors->values[p] = 0.01 * draw.normal();
    const DhChain model = chain.with_joint_errors(errors);
    const auto params = identified_parameters(model, {});
    Rng rng(6);
    const Eigen::MatrixXd Q = sample_configurations(chain, 4, rng);
    const double h = 1e-6;
    for (Eigen::Index n = 0; n < Q.cols(); ++n) {
      const Eigen::MatrixXd J = pose_jacobian(model, Q.col(n).data(), params);
      for (std::size_t c = 0; c < params.size(); ++c) {
        if (params[c].kind != kJointError) continue;
        auto shifted = [&](double delta) {
          auto e = std::make_shared<JointErrors>(*errors);
          e->values[params[c].term] += delta;
          return chain.with_joint_errors(e).forward(Q.col(n).data());
        };
        const Pose plus = shifted(h), minus = shifted(-h);
        const Eigen::Vector3d dp = (plus.t - minus.t) / (2 * h);
        const Eigen::Vector3d dw = rotation_log(plus.R * minus.R.transpose()) / (2 * h);
        CAPTURE(c);
        CHECK((dp - J.col(Eigen::Index(c)).head<3>()).norm() <= 1e-5 * std::max(1.0, dp.norm()));
        CHECK((dw - J.col(Eigen::Index(c)).tail<3>()).norm() <= 1e-7);
      }
    }
  }
}

TEST_CASE("an arm whose joints follow the model exactly is identified to the noise-free floor") {
  const DhChain nominal = icub();
  const Inertials in = draw_inertials(nominal, 7);
  Eigen::VectorXd c(nominal.dof());
  for (int j = 0; j < nominal.dof(); ++j) c[j] = 0.05 * kDeg * (1 + j % 3);
  const auto errors = lumped(nominal, in, c, 2);
  Rng draw(10);
  for (Eigen::Index p = 0; p < errors->values.size(); ++p)
    if (!errors->terms[std::size_t(p)].compliance())
      errors->values[p] = 0.05 * kDeg * draw.normal();
  const DhChain truth = nominal.with_joint_errors(errors);
  Rng rng(11);
  const Eigen::MatrixXd Q = sample_configurations(nominal, 300, rng);
  const Eigen::MatrixXd Qtest = sample_configurations(nominal, 100, rng);
  IdentificationOptions o;
  o.joint_errors = {.compliance = ComplianceForm::Lumped, .harmonics = 2};
  const IdentificationResult r = identify_dh(nominal, Q, truth.forward_batch(Q), o);
  REQUIRE(r.chain.joint_errors() != nullptr);
  CHECK(r.parameters == int(identified_parameters(nominal, o).size() + errors->terms.size()));
  CHECK(r.rms_position_mm <= 1e-9);
  double held_out = 0, before = 0;
  for (Eigen::Index n = 0; n < Qtest.cols(); ++n) {
    const Eigen::Vector3d t = truth.forward(Qtest.col(n).data()).t;
    held_out = std::max(held_out, (r.chain.forward(Qtest.col(n).data()).t - t).norm());
    before = std::max(before, (nominal.forward(Qtest.col(n).data()).t - t).norm());
  }
  CHECK(before >= 0.5);  // the errors matter
  CHECK(held_out <= 1e-6);
  // Without the joint error terms the same data leave a residual.
  const IdentificationResult plain = identify_dh(nominal, Q, truth.forward_batch(Q), {});
  CHECK(plain.rms_position_mm >= 100 * r.rms_position_mm + 0.01);
}

TEST_CASE("a robot file holds the gravity and the joint errors and reads back to the same arm") {
  const DhChain nominal = icub();
  REQUIRE(nominal.gravity() == Eigen::Vector3d(-9.81, 0, 0));  // the iCub file says so
  const auto errors = lumped(nominal, draw_inertials(nominal, 2),
                             Eigen::VectorXd::Constant(nominal.dof(), 0.1 * kDeg), 1);
  const DhChain arm = nominal.with_joint_errors(errors);
  const std::string text = robot_to_toml(arm);
  const DhChain back = parse_robot(text, "arm.toml");
  REQUIRE(back.joint_errors() != nullptr);
  CHECK(back.gravity() == arm.gravity());
  CHECK(back.joint_errors()->values == arm.joint_errors()->values);
  Rng rng(3);
  const Eigen::MatrixXd Q = sample_configurations(arm, 20, rng);
  CHECK(back.forward_batch(Q) == arm.forward_batch(Q));

  // A renamed or missing term is an error naming the table.
  std::string renamed = text;
  renamed.replace(renamed.find("j0 sin q"), 8, "j0 sin 9q");
  const std::string error = thrown_message([&] { parse_robot(renamed, "arm.toml"); });
  CHECK(error.find("arm.toml:") != std::string::npos);
  CHECK(error.find("joint_errors.term 0: field 'name' must be 'j0 sin q'") != std::string::npos);
  std::string cut = text.substr(0, text.rfind("[[joint_errors.term]]"));
  CHECK(thrown_message([&] {
          parse_robot(cut, "arm.toml");
        }).find("[[joint_errors.term]] tables") != std::string::npos);
}

TEST_CASE("a chain with joint errors is refused where it cannot be held") {
  const DhChain nominal = icub();
  const DhChain arm = nominal.with_joint_errors(std::make_shared<JointErrors>(
      zero_joint_errors(nominal, {.compliance = ComplianceForm::None, .harmonics = 1})));
  CHECK_THROWS_AS(origin_form(arm), ConfigError);
  JointErrors wrong = zero_joint_errors(nominal, {.harmonics = 1});
  wrong.values.conservativeResize(wrong.values.size() - 1);
  CHECK_THROWS_AS(nominal.with_joint_errors(std::make_shared<JointErrors>(wrong)), ConfigError);
}

TEST_CASE("identification names the joint error combinations the poses cannot separate") {
  const DhChain icub_arm = icub();  // gravity along the base x axis: joint 1 is horizontal
  Rng rng(12);
  // 60 poses give 360 rows for the 166 parameters: enough, and cheap under emulation.
  const Eigen::MatrixXd Q = sample_configurations(icub_arm, 60, rng);
  const JointErrorShape shape{.compliance = ComplianceForm::Lumped, .harmonics = 1};
  IdentificationOptions o;
  o.joint_errors = shape;
  const auto names_in = [](const IdentificationResult& r) {
    std::set<std::string> names;
    for (const auto& direction : r.unidentifiable)
      for (const auto& [name, weight] : direction) names.insert(name);
    return names;
  };
  const auto first_joint_terms = [&](const DhChain& chain, bool compliance) {
    std::set<std::string> names;
    for (const JointErrorTerm& t : joint_error_terms(chain, shape))
      if (t.joint == 0 && t.compliance() == compliance) names.insert(term_name(t));
    return names;
  };
  const std::set<std::string> compliance_1 = first_joint_terms(icub_arm, true);
  const std::set<std::string> harmonics_1 = first_joint_terms(icub_arm, false);
  REQUIRE(!compliance_1.empty());
  REQUIRE(harmonics_1.size() == 2);

  SUBCASE("a horizontal first joint: its first link's torque is a first harmonic of its angle") {
    const IdentificationResult r = identify_dh(icub_arm, Q, icub_arm.forward_batch(Q), o);
    // Some direction mixes a compliance term of joint 1 with its sin q or cos q.
    bool mixed = false;
    for (const auto& direction : r.unidentifiable) {
      bool c = false, h = false;
      for (const auto& [name, weight] : direction) {
        c = c || compliance_1.count(name) > 0;
        h = h || harmonics_1.count(name) > 0;
      }
      mixed = mixed || (c && h);
    }
    CHECK(mixed);
    CHECK(r.rank < r.parameters);
  }
  SUBCASE("a vertical first joint carries no gravity torque: none of its compliance terms") {
    // Gravity along joint 1's axis in the frame of the poses (behind the torso links, which
    // are held: the rotation rows of the pose Jacobian's column of its offset).
    const Eigen::VectorXd q0 = Q.col(0);
    const Eigen::Vector3d axis =
        pose_jacobian(icub_arm, q0.data(), {{icub_arm.active_link(0), 3}}).col(0).tail<3>();
    REQUIRE(axis.norm() == doctest::Approx(1.0));
    const DhChain vertical = icub_arm.with_gravity(-9.81 * axis);
    const IdentificationResult r = identify_dh(vertical, Q, vertical.forward_batch(Q), o);
    // Each is a direction by itself, of weight 1: its Jacobian column vanishes.
    std::set<std::string> alone;
    for (const auto& direction : r.unidentifiable)
      if (direction.size() == 1 && direction[0].second == 1.0) alone.insert(direction[0].first);
    for (const std::string& name : compliance_1) CHECK(alone.count(name) == 1);
    // Joint 2 is horizontal then: the hand's weight, far from its axis, loads it.
    int checked = 0;
    for (const JointErrorTerm& t : joint_error_terms(icub_arm, shape))
      if (t.joint == 1 && t.compliance() && t.moment < 0 && t.link == icub_arm.num_links() - 1) {
        CHECK(alone.count(term_name(t)) == 0);
        ++checked;
      }
    CHECK(checked == 1);
    CHECK(int(r.unidentifiable.size()) == r.parameters - r.rank);
  }
  SUBCASE("the DH table alone: no joint error term is named") {
    const IdentificationResult r = identify_dh(icub_arm, Q, icub_arm.forward_batch(Q), {});
    for (const std::string& name : names_in(r)) CHECK(name.rfind("link", 0) == 0);
    CHECK(int(r.unidentifiable.size()) == r.parameters - r.rank);
  }
}
