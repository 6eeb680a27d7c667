#include "alcal/kinematics/joint_errors.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "alcal/core/error.hpp"
#include "alcal/core/units.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/io/scenario_file.hpp"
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

namespace {

// The simulator's compliant iCub: 0.1°/(N m) and point masses at the end of each link.
NonGeometricErrors compliant_truth(const DhChain& chain) {
  NonGeometricErrors truth;
  truth.compliance_deg_per_nm = 0.1;
  truth.link_mass_kg = {0, 0, 0, 0.2, 0.2, 0.8, 0.2, 0.5, 0.1, 0.2};
  truth.gravity = chain.gravity();
  return truth;
}

// Its loads as inertials: the masses, no moments.
Inertials point_masses(const NonGeometricErrors& truth) {
  Inertials in;
  in.mass = truth.link_mass_kg;
  in.moment.assign(in.mass.size(), Eigen::Vector3d::Zero());
  return in;
}

}  // namespace

TEST_CASE("the lumped model reproduces the simulator's compliance, written apart from it") {
  // The simulator's point masses sit at the end of each link: the lumped terms with those
  // masses and no moments.
  const DhChain chain = icub();
  const NonGeometricErrors truth = compliant_truth(chain);
  const TrueRobot robot(chain, truth, Rng(1));
  const Inertials in = point_masses(truth);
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
  o.joint_error_prior_deg = 0;  // exact data: nothing to hold back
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

TEST_CASE("the joint error prior keeps a lumped model sane from fewer poses than it has terms" *
          doctest::test_suite("slow")) {
  // The compliant scenario's arm (the simulator's own compliance and encoder harmonics),
  // 10 poses: 60 rows for 36 geometric and 154 joint error parameters.
  const Scenario scenario = load_scenario(test::data_path("scenarios/compliant.toml"));
  const TrueRobot truth = scenario.true_robot();
  Rng rng(12);
  const Eigen::MatrixXd Q = sample_configurations(scenario.nominal, 10, rng);
  const Eigen::MatrixXd Y = measure_batch(truth, Q, scenario.noise, rng);
  const Eigen::MatrixXd Qtest = sample_configurations(scenario.nominal, 200, rng);
  const Eigen::MatrixXd Ytest = truth.poses(Qtest);
  const auto held_out_mm = [&](const DhChain& model) {
    return (model.forward_batch(Qtest) - Ytest).topRows(3).colwise().norm().mean();
  };
  IdentificationOptions o;
  o.joint_errors = {.compliance = ComplianceForm::Lumped, .harmonics = 3};
  const double with_prior = held_out_mm(identify_dh(scenario.nominal, Q, Y, o).chain);
  o.joint_error_prior_deg = 0;
  const double without = held_out_mm(identify_dh(scenario.nominal, Q, Y, o).chain);
  const double geometry_only = held_out_mm(identify_dh(scenario.nominal, Q, Y, {}).chain);
  CAPTURE(with_prior);
  CAPTURE(without);
  CAPTURE(geometry_only);
  CHECK(with_prior < geometry_only);
  CHECK(without > 3 * geometry_only);  // the terms fit the few poses and miss elsewhere
}

TEST_CASE("the joint error values' standard deviations match their spread over noise draws") {
  const DhChain nominal = icub();
  auto errors = std::make_shared<JointErrors>(zero_joint_errors(nominal, {.harmonics = 1}));
  for (Eigen::Index p = 0; p < errors->values.size(); ++p)
    errors->values[p] = 0.05 * kDeg * double(p % 3 + 1);
  const DhChain truth = nominal.with_joint_errors(errors);
  Rng rng(23);
  const Eigen::MatrixXd Q = sample_configurations(nominal, 40, rng);
  const Eigen::MatrixXd exact = truth.forward_batch(Q);
  // Noise of the same size in each row's weight: 0.05 mm, and 0.05 mm / 100 per rad.
  IdentificationOptions o;
  o.joint_errors = {.harmonics = 1};
  o.joint_error_prior_deg = 0;
  const int draws = 40;
  const Eigen::Index T = errors->values.size();
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(T), square = sum, reported = sum;
  for (int d = 0; d < draws; ++d) {
    Eigen::MatrixXd Y = exact;
    for (Eigen::Index n = 0; n < Y.cols(); ++n) {
      Y.col(n).head<3>() += 0.05 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
      const Eigen::Vector3d w =
          0.05 / o.orientation_weight * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
      const Eigen::Quaterniond turned =
          Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized())) *
          Eigen::Quaterniond(Y(3, n), Y(4, n), Y(5, n), Y(6, n));
      Y.col(n).tail<4>() << turned.w(), turned.x(), turned.y(), turned.z();
    }
    const IdentificationResult fit = identify_dh(nominal, Q, Y, o);
    const JointErrors& got = *fit.chain.joint_errors();
    REQUIRE(got.std.size() == T);
    sum += got.values;
    square += got.values.cwiseAbs2();
    reported += got.std;
  }
  const Eigen::VectorXd spread =
      ((square - sum.cwiseAbs2() / draws) / (draws - 1)).cwiseMax(0).cwiseSqrt();
  reported /= draws;
  // Over the terms, the reported σ against the spread: 40 draws fix a σ to about 11 %.
  std::vector<double> ratio;
  for (Eigen::Index p = 0; p < T; ++p) ratio.push_back(reported[p] / spread[p]);
  std::sort(ratio.begin(), ratio.end());
  CAPTURE(ratio.front());
  CAPTURE(ratio[ratio.size() / 2]);
  CAPTURE(ratio.back());
  CHECK(ratio[ratio.size() / 2] > 0.85);
  CHECK(ratio[ratio.size() / 2] < 1.15);
  CHECK(ratio.front() > 0.6);
  CHECK(ratio.back() < 1.6);
  // The robot file keeps them.
  const DhChain back =
      parse_robot(robot_to_toml(identify_dh(nominal, Q, exact, o).chain), "arm.toml");
  REQUIRE(back.joint_errors()->std.size() == T);
}

TEST_CASE("harmonics of the motors' angles deflect a joint at its gear ratio and are identified") {
  const DhChain nominal = icub();
  std::vector<double> ratios;
  for (int j = 0; j < nominal.dof(); ++j) ratios.push_back(j % 3 == 2 ? 0.0 : 50.0 + 10.0 * j);
  const JointErrorShape shape{.harmonics = 1, .gear_harmonics = 2, .gear_ratios = ratios};
  auto errors = std::make_shared<JointErrors>(zero_joint_errors(nominal, shape));
  std::size_t expected = 0;
  for (int j = 0; j < nominal.dof(); ++j) expected += 2 + (ratios[std::size_t(j)] > 0 ? 4 : 0);
  CHECK(errors->terms.size() == expected);
  std::set<std::string> names;
  for (const JointErrorTerm& t : errors->terms) names.insert(term_name(t));
  CHECK(names.count("j0 gear cos 2q") == 1);
  CHECK(names.count("j2 gear sin q") == 0);  // no ratio, no motor terms

  // One term at a time: the joint reaches q + value x sin(h N q), written out here.
  Rng rng(21);
  const Eigen::MatrixXd Q = sample_configurations(nominal, 300, rng);
  for (std::size_t p = 0; p < errors->terms.size(); ++p) {
    const JointErrorTerm& t = errors->terms[p];
    if (t.gear_ratio == 0) continue;
    auto one = std::make_shared<JointErrors>(*errors);
    one->values[Eigen::Index(p)] = 1e-3;
    const DhChain arm = nominal.with_joint_errors(one);
    const Eigen::VectorXd q = Q.col(Eigen::Index(p));
    const double angle = t.harmonic * ratios[std::size_t(t.joint)] * q[t.joint];
    Eigen::VectorXd reached = q;
    reached[t.joint] += 1e-3 * (t.cosine ? std::cos(angle) : std::sin(angle));
    CAPTURE(term_name(t));
    CHECK((arm.joint_angles(q.data()) - reached).cwiseAbs().maxCoeff() <= 1e-15);
  }

  // An arm whose motors follow the model exactly is identified to the noise-free floor.
  Rng draw(22);
  for (Eigen::Index p = 0; p < errors->values.size(); ++p)
    errors->values[p] = 0.02 * kDeg * draw.normal();
  const DhChain truth = nominal.with_joint_errors(errors);
  IdentificationOptions o;
  o.joint_errors = shape;
  o.joint_error_prior_deg = 0;
  const IdentificationResult r = identify_dh(nominal, Q, truth.forward_batch(Q), o);
  REQUIRE(r.chain.joint_errors() != nullptr);
  CHECK(r.rms_position_mm <= 1e-9);
  o.joint_errors = {.harmonics = 1};  // without the motors' terms a residual is left
  CHECK(identify_dh(nominal, Q, truth.forward_batch(Q), o).rms_position_mm >= 1e-3);

  // The robot file keeps the ratios; a wrong count or a missing ratio is refused.
  const DhChain back = parse_robot(robot_to_toml(truth), "arm.toml");
  REQUIRE(back.joint_errors() != nullptr);
  CHECK(back.joint_errors()->shape == shape);
  CHECK(back.forward_batch(Q) == truth.forward_batch(Q));
  CHECK(thrown_message([&] {
          zero_joint_errors(nominal, {.gear_harmonics = 1, .gear_ratios = {100.0}});
        }).find("gear_ratios has 1 ratios; robot") != std::string::npos);
  CHECK(thrown_message([&] {
          zero_joint_errors(nominal, {.gear_harmonics = 1});
        }).find("gear_ratios are not given") != std::string::npos);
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

namespace {

// `chain` with `in` as its links' loads (the moments in kg mm).
DhChain with_loads(const DhChain& chain, const Inertials& in) {
  std::vector<ChainLink> links = chain.links();
  for (std::size_t k = 0; k < links.size(); ++k) {
    links[k].mass_kg = in.mass[k];
    links[k].moment_kg_mm = 1e3 * in.moment[k];
  }
  return DhChain(links, chain.base(), chain.name()).with_gravity(chain.gravity());
}

}  // namespace

TEST_CASE("compliance form joints: each joint's regressor is the gravity torque of the loads") {
  for (const DhChain& chain : arms()) {
    CAPTURE(chain.name());
    const Inertials in = draw_inertials(chain, 13);
    const DhChain loaded = with_loads(chain, in);
    const JointErrors e = zero_joint_errors(loaded, {.compliance = ComplianceForm::Joints});
    REQUIRE(e.terms.size() == std::size_t(chain.dof()));
    Rng rng(14);
    const Eigen::MatrixXd Q = sample_configurations(chain, 20, rng);
    FkWorkspace ws(loaded);
    Eigen::VectorXd r(e.values.size());
    for (Eigen::Index n = 0; n < Q.cols(); ++n) {
      const Eigen::VectorXd q = Q.col(n);
      loaded.geometric_frames(q.data(), ws);
      joint_error_regressors(loaded, e, q.data(), ws, r);
      const Eigen::VectorXd tau = torques_from_potential(chain, in, q);
      CHECK((r - tau).cwiseAbs().maxCoeff() <= 1e-7 * tau.cwiseAbs().maxCoeff());
    }
  }
  // A payload at the tip is a load of the last link.
  const DhChain chain = icub();
  Inertials in = draw_inertials(chain, 15);
  const JointErrorShape payload{.compliance = ComplianceForm::Joints,
                                .payload_kg = 1.5,
                                .payload_com_mm = Eigen::Vector3d(10, -20, 60)};
  const JointErrors with_payload = zero_joint_errors(with_loads(chain, in), payload);
  in.mass.back() += 1.5;
  in.moment.back() += 1.5e-3 * Eigen::Vector3d(10, -20, 60);
  const JointErrors heavier =
      zero_joint_errors(with_loads(chain, in), {.compliance = ComplianceForm::Joints});
  CHECK(with_payload.loads.back().mass_kg == doctest::Approx(heavier.loads.back().mass_kg));
  CHECK((with_payload.loads.back().moment_kg_mm - heavier.loads.back().moment_kg_mm).norm() <
        1e-12);
  // Without loads, the form is refused with what to give.
  CHECK(thrown_message([&] {
          zero_joint_errors(chain, {.compliance = ComplianceForm::Joints});
        }).find("needs the links' masses and centres of mass") != std::string::npos);
}

TEST_CASE("compliance form joints reproduces the simulator's compliance, written apart from it") {
  const DhChain chain = icub();
  const NonGeometricErrors truth = compliant_truth(chain);
  const TrueRobot robot(chain, truth, Rng(1));
  Inertials in = point_masses(truth);
  in.mass[0] = 1e-3;  // a load the simulator leaves out, on a link before every joint
  auto e = std::make_shared<JointErrors>(
      zero_joint_errors(with_loads(chain, in), {.compliance = ComplianceForm::Joints}));
  e->values.setConstant(truth.compliance_deg_per_nm * kDeg);
  const DhChain model = with_loads(chain, in).with_joint_errors(e);
  Rng rng(2);
  const Eigen::MatrixXd Q = sample_configurations(chain, 50, rng);
  const ArmState state = robot.start_state();
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    const Eigen::VectorXd a = robot.actual_angles(Q.col(n).data(), state);
    CHECK((a - model.joint_angles(Q.col(n).data())).cwiseAbs().maxCoeff() <= 1e-12);
    CHECK((a - Q.col(n)).cwiseAbs().maxCoeff() >= 1e-3 * kDeg);
  }
}

TEST_CASE("compliance form joints and a payload are identified to the noise-free floor") {
  const DhChain nominal = with_loads(icub(), draw_inertials(icub(), 16));
  const JointErrorShape shape{.compliance = ComplianceForm::Joints,
                              .harmonics = 1,
                              .payload_kg = 0.4,
                              .payload_com_mm = Eigen::Vector3d(0, 0, 80)};
  auto errors = std::make_shared<JointErrors>(zero_joint_errors(nominal, shape));
  Rng draw(17);
  for (Eigen::Index p = 0; p < errors->values.size(); ++p)
    errors->values[p] = (errors->terms[std::size_t(p)].joint_compliance() ? 0.1 : 0.03) * kDeg *
                        (1 + draw.uniform(0, 1));
  const DhChain truth = nominal.with_joint_errors(errors);
  Rng rng(18);
  const Eigen::MatrixXd Q = sample_configurations(nominal, 200, rng);
  const Eigen::MatrixXd Qtest = sample_configurations(nominal, 100, rng);
  IdentificationOptions o;
  o.joint_errors = shape;
  o.joint_error_prior_deg = 0;  // exact data: nothing to hold back
  const IdentificationResult r = identify_dh(nominal, Q, truth.forward_batch(Q), o);
  REQUIRE(r.chain.joint_errors() != nullptr);
  CHECK(r.rms_position_mm <= 1e-9);
  CHECK((r.chain.forward_batch(Qtest) - truth.forward_batch(Qtest)).cwiseAbs().maxCoeff() <= 1e-6);
  // The written robot holds the loads and the payload, and reads back to the same arm.
  const DhChain back = parse_robot(robot_to_toml(r.chain), "arm.toml");
  CHECK(back.joint_errors()->shape.payload_kg == 0.4);
  CHECK((back.forward_batch(Qtest) - r.chain.forward_batch(Qtest)).cwiseAbs().maxCoeff() <= 1e-9);
}

#ifdef ALCAL_HAVE_URDF
TEST_CASE("a URDF's inertials become the loads of the chain links they move with") {
  // base -j1-> a (1 kg at 0.1 x) -fixed 0.2 z, turned 90° about z-> b (2 kg at its origin,
  // a box beside the path at 0.05 y of b, -0.05 x of a: 0.5 kg) -j2-> c (3 kg at 0.3 x)
  // -fixed-> tip (massless).
  const std::string urdf = R"(<robot name="two">
  <link name="base"/>
  <link name="a"><inertial><mass value="1"/><origin xyz="0.1 0 0"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="b"><inertial><mass value="2"/><origin xyz="0 0 0"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="box"><inertial><mass value="0.5"/><origin xyz="0 0 0"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="c"><inertial><mass value="3"/><origin xyz="0.3 0 0"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="f" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0 0 0.2" rpy="0 0 1.5707963267948966"/></joint>
  <joint name="side" type="fixed"><parent link="b"/><child link="box"/><origin xyz="0 0.05 0"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="t" type="fixed"><parent link="c"/><child link="tip"/><origin xyz="0.5 0 0"/></joint>
</robot>)";
  const SerialChain chain = parse_urdf(urdf, "two.urdf", {"base", "tip"}).chain;
  REQUIRE(chain.num_links() == 3);
  CHECK(chain.links()[0].mass_kg == doctest::Approx(3.5));
  CHECK((chain.links()[0].moment_kg_mm - Eigen::Vector3d(75, 0, 500)).norm() < 1e-9);
  CHECK(chain.links()[1].mass_kg == doctest::Approx(3));
  CHECK((chain.links()[1].moment_kg_mm - Eigen::Vector3d(900, 0, 0)).norm() < 1e-9);
  CHECK(chain.links()[2].mass_kg == 0);
}
#endif
