#include "alcal/measure/cell_identification.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "alcal/core/error.hpp"
#include "alcal/core/rng.hpp"
#include "alcal/core/units.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/measure/target_errors.hpp"
#include "six_axis_arm.hpp"

using namespace alcal;

namespace {

SerialChain six_axis_dh() { return test::six_axis_dh_arm(); }
SerialChain six_axis_arm() { return test::six_axis_origin_arm(); }

Eigen::Matrix3d random_rotation(Rng& rng) {
  Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  return q.normalized().toRotationMatrix();
}

// The arm with every parameter outside the documented gauge and the duplicates alcal holds
// perturbed: nothing of the
// first joint nor of the tool, not the second origin's translation along, or rotation
// about, the first axis,
// of the last joint its origin's tx, ty, rx, ry only.
SerialChain perturbed_in_gauge(const SerialChain& nominal, Rng& rng) {
  const auto params = identified_parameters(nominal, {});
  const Eigen::Vector3d along =
      nominal.links()[1].origin.R.transpose() * nominal.links()[0].axis.normalized();
  Eigen::VectorXd step = Eigen::VectorXd::Zero(Eigen::Index(params.size()));
  for (std::size_t c = 0; c < params.size(); ++c) {
    const int link = params[c].link, kind = params[c].kind;
    // The duplicates alcal holds: an origin's rotation about and translation along its own
    // axis (z), its rotation about the previous axis, its tangential translation about a
    // parallel previous axis.
    if (kind == kOriginTranslationX + 2 || kind == kOriginRotationX + 2) continue;
    if (link > 0 && kind >= kOriginTranslationX) {
      const ChainLink& l = nominal.links()[std::size_t(link)];
      const Eigen::Vector3d axis = nominal.links()[std::size_t(link) - 1].axis.normalized();
      const Eigen::Vector3d prev = l.origin.R.transpose() * axis;
      if (kind >= kOriginRotationX && std::abs(prev[kind - kOriginRotationX]) > 0.5) continue;
      // After a parallel axis: the tangential translation.
      const Eigen::Vector3d off = l.origin.t - l.origin.t.dot(axis) * axis;
      if (kind < kOriginRotationX && std::abs(prev.z()) > 0.5 && off.norm() > 1e-9 &&
          std::abs((l.origin.R.transpose() *
                    axis.cross(off).normalized())[kind - kOriginTranslationX]) > 0.5)
        continue;
    }
    const bool translation = kind >= kOriginTranslationX && kind < kOriginRotationX;
    bool held = link == 0 || link == 6;
    if (link == 1 && kind >= kOriginTranslationX)
      held |= std::abs(along[(kind - kOriginTranslationX) % 3]) > 0.5;
    if (link == 5)
      held |= kind == 3 || kind == kOriginTranslationX + 2 || kind == kOriginRotationX + 2;
    if (!held) step[Eigen::Index(c)] = translation ? 1.5 * rng.normal() : 0.01 * rng.normal();
  }
  return with_parameter_step(nominal, nominal, params, step, step);
}

// A cell of one station placed up to `reach` mm away in any orientation, and `targets`
// targets of `kind` 40–120 mm from the flange.
SensorCell random_cell(int targets, TargetKind kind, double reach, Rng& rng) {
  SensorCell c;
  SensorStation s;
  s.base_from_sensor.R = random_rotation(rng);
  s.base_from_sensor.t =
      Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).normalized() *
      rng.uniform(0, reach);
  c.stations.push_back(s);
  for (int k = 0; k < targets; ++k) {
    Target t;
    t.id = k;
    t.kind = kind;
    t.offset.t =
        Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0, 1)).normalized() *
        rng.uniform(40, 120);
    if (kind == TargetKind::Pose) t.offset.R = random_rotation(rng);
    c.targets.push_back(t);
  }
  return c;
}

// What the cell's sensor measures of `truth` at Q: every target of every configuration.
MeasurementSet measure(const SerialChain& truth, const SensorCell& cell, const Eigen::MatrixXd& Q,
                       double noise_mm, Rng& rng) {
  MeasurementSet m;
  m.kind = cell.targets.front().kind;
  m.source = "simulated.csv";
  const Eigen::Index M = Q.cols() * Eigen::Index(cell.targets.size());
  m.Q.resize(Q.rows(), M);
  m.Y.resize(m.kind == TargetKind::Pose ? 7 : 3, M);
  m.sigma_mm = Eigen::VectorXd::Constant(M, noise_mm);
  m.sigma_deg = Eigen::VectorXd::Zero(M);
  const Pose sensor = cell.stations.front().base_from_sensor.inverse();
  Eigen::Index r = 0;
  for (Eigen::Index n = 0; n < Q.cols(); ++n)
    for (const Target& t : cell.targets) {
      const Pose y = sensor.compose(predicted_in_base(t, truth.forward(Q.col(n).data())));
      m.Q.col(r) = Q.col(n);
      m.Y.col(r).head<3>() =
          y.t + noise_mm * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
      if (m.kind == TargetKind::Pose) m.Y.col(r).tail<4>() = quaternion_from_rotation(y.R);
      m.target.push_back(t.id);
      m.config.push_back(int(n));
      m.station.push_back(0);
      m.line.push_back(int(r) + 2);
      ++r;
    }
  return m;
}

double max_target_error(const CellIdentificationResult& r, const MeasurementSet& m) {
  return target_errors(r.chain.forward_batch(m.Q), m, r.cell).position_mm.maxCoeff();
}

SensorCell unknown_like(const SensorCell& truth) {
  SensorCell c = truth;
  for (auto& s : c.stations) s.base_from_sensor = Pose{};
  for (auto& t : c.targets) t.offset = Pose{};
  return c;
}

}  // namespace

TEST_CASE("identification recovers a perturbed 6-axis arm, the sensor frame and three targets") {
  const SerialChain nominal = six_axis_arm();
  Rng rng(11);
  const SerialChain truth = perturbed_in_gauge(nominal, rng);
  const SensorCell cell = random_cell(3, TargetKind::Point, 4000, rng);
  const MeasurementSet m = measure(truth, cell, sample_configurations(nominal, 60, rng), 0, rng);
  const CellIdentificationResult r = identify_with_cell(nominal, m, unknown_like(cell));
  CHECK(r.rejected.empty());
  CHECK(max_target_error(r, m) < 1e-9);
  const Pose& T = r.cell.stations.front().base_from_sensor;
  const Pose& T0 = cell.stations.front().base_from_sensor;
  CHECK((T.t - T0.t).norm() < 1e-9);
  CHECK(Eigen::AngleAxisd(T.R * T0.R.transpose()).angle() < 1e-9);
  for (int k = 0; k < 3; ++k)
    CHECK((r.cell.target(k)->offset.t - cell.target(k)->offset.t).norm() < 1e-9);
  CHECK(r.cell.stations.front().outcome == BlockOutcome::Identified);
  // The identified arm, not only the fitted points: fresh configurations too.
  const MeasurementSet fresh =
      measure(truth, cell, sample_configurations(nominal, 50, rng), 0, rng);
  CHECK(max_target_error(r, fresh) < 1e-8);
}

TEST_CASE("the measurement Jacobian's kinematic and frame blocks match central differences") {
  const SerialChain nominal = six_axis_arm();
  Rng rng(5);
  const SerialChain chain = perturbed_in_gauge(nominal, rng);
  const auto params = identified_parameters(chain, {});
  for (TargetKind kind : {TargetKind::Point, TargetKind::Pose}) {
    CAPTURE(target_kind_name(kind));
    SensorCell cell = random_cell(2, kind, 3000, rng);
    const MeasurementSet m = measure(chain, cell, sample_configurations(chain, 4, rng), 0.5, rng);
    const MeasurementLinearization at = linearize_measurements(chain, m, cell, params);
    const double h = 1e-6;
    for (Eigen::Index c = 0; c < at.jacobian.cols(); ++c) {
      Eigen::VectorXd step = Eigen::VectorXd::Zero(at.jacobian.cols());
      step[c] = h;
      const auto [c_plus, cell_plus] = step_measurement_model(chain, cell, params, step);
      const auto [c_minus, cell_minus] = step_measurement_model(chain, cell, params, -step);
      const Eigen::VectorXd numeric =
          (linearize_measurements(c_plus, m, cell_plus, {}).residual -
           linearize_measurements(c_minus, m, cell_minus, {}).residual) /
          (2 * h);
      CAPTURE(c);
      CHECK((numeric - at.jacobian.col(c)).norm() <= 1e-5 * (1 + numeric.norm()));
    }
  }
}

TEST_CASE("registration starts identification from any sensor placement within 5 m") {
  const SerialChain nominal = six_axis_arm();
  Rng rng(21);
  const SerialChain truth = perturbed_in_gauge(nominal, rng);
  int converged = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const SensorCell cell = random_cell(1 + trial % 3, TargetKind::Point, 5000, rng);
    const MeasurementSet m = measure(truth, cell, sample_configurations(nominal, 30, rng), 0, rng);
    const CellIdentificationResult r = identify_with_cell(nominal, m, unknown_like(cell));
    converged += max_target_error(r, m) < 1e-6 ? 1 : 0;
  }
  CHECK(converged == 100);
}

TEST_CASE("rank with unknown frames: 27 for one point target, 33 for three, 30 for a pose target") {
  const SerialChain nominal = six_axis_arm();
  Rng rng(3);
  const SerialChain truth = perturbed_in_gauge(nominal, rng);
  const std::pair<int, TargetKind> cases[] = {
      {1, TargetKind::Point}, {3, TargetKind::Point}, {1, TargetKind::Pose}};
  const int expected[] = {27, 33, 30};
  for (int k = 0; k < 3; ++k) {
    const SensorCell cell = random_cell(cases[k].first, cases[k].second, 2000, rng);
    const MeasurementSet m = measure(truth, cell, sample_configurations(nominal, 60, rng), 0, rng);
    const CellIdentificationResult r = identify_with_cell(nominal, m, unknown_like(cell));
    CHECK(r.observability.rank == expected[k]);
    // A revolute origin's rotation about its own axis duplicates the joint's zero: held.
    const auto report = std::find_if(r.parameters.begin(), r.parameters.end(),
                                     [](const auto& p) { return p.name == "link2.origin.rz"; });
    REQUIRE(report != r.parameters.end());
    CHECK(report->role == ParameterRole::HeldDuplicate);
    // With those duplicates held the origin form is minimal here: nothing left to truncate.
    CHECK(r.observability.unidentifiable.empty());
  }
  // The same arm as a DH table: the parallel second and third axes leave their d's
  // translating along one direction, which the report names.
  const SerialChain dh_arm = six_axis_dh();
  const SensorCell cell = random_cell(1, TargetKind::Point, 2000, rng);
  const MeasurementSet m = measure(dh_arm, cell, sample_configurations(dh_arm, 60, rng), 0, rng);
  const CellIdentificationResult r = identify_with_cell(dh_arm, m, unknown_like(cell));
  bool named = false;
  for (const auto& direction : r.observability.unidentifiable) {
    bool d1 = false, d2 = false;
    for (const auto& [name, w] : direction) {
      d1 |= name == "link1.d";
      d2 |= name == "link2.d";
    }
    named |= d1 && d2;
  }
  CHECK(named);
}

TEST_CASE("2 % gross rows (zeros, 50 mm jumps) leave the result within the noise, each reported") {
  const SerialChain nominal = six_axis_arm();
  Rng rng(17);
  const SerialChain truth = perturbed_in_gauge(nominal, rng);
  const SensorCell cell = random_cell(3, TargetKind::Point, 3000, rng);
  const double noise = 0.02;
  const MeasurementSet clean =
      measure(truth, cell, sample_configurations(nominal, 100, rng), noise, rng);
  MeasurementSet dirty = clean;
  std::vector<Eigen::Index> bad;
  for (Eigen::Index r = 7; r < dirty.size() && bad.size() < 6; r += 47) {
    if (bad.size() % 2 == 0)
      dirty.Y.col(r).setZero();
    else
      dirty.Y(0, r) += 50;
    bad.push_back(r);
  }
  const CellIdentificationResult a = identify_with_cell(nominal, clean, unknown_like(cell));
  const CellIdentificationResult b = identify_with_cell(nominal, dirty, unknown_like(cell));
  std::vector<Eigen::Index> rejected;
  for (const auto& row : b.rejected) rejected.push_back(row.row);
  for (Eigen::Index r : bad) CHECK(std::count(rejected.begin(), rejected.end(), r) == 1);
  CHECK(rejected.size() <= bad.size() + 2);
  const MeasurementSet fresh =
      measure(truth, cell, sample_configurations(nominal, 200, rng), 0, rng);
  const Eigen::VectorXd ea =
      target_errors(a.chain.forward_batch(fresh.Q), fresh, a.cell).position_mm;
  const Eigen::VectorXd eb =
      target_errors(b.chain.forward_batch(fresh.Q), fresh, b.cell).position_mm;
  CHECK(ea.mean() < 2 * noise);
  CHECK(std::abs(eb.mean() - ea.mean()) < noise);
}

TEST_CASE("a joint that never moves is reported and held, not a failure") {
  const SerialChain nominal = six_axis_arm();
  Rng rng(9);
  const SerialChain truth = perturbed_in_gauge(nominal, rng);
  const SensorCell cell = random_cell(1, TargetKind::Point, 2000, rng);
  Eigen::MatrixXd Q = sample_configurations(nominal, 60, rng);
  Q.row(3).setConstant(0.3);
  MeasurementSet m = measure(truth, cell, Q, 0, rng);
  for (Eigen::Index r = 0; r < m.size(); ++r)
    m.Q(3, r) += 1e-5 * rng.normal();  // its encoder's noise
  const CellIdentificationResult r = identify_with_cell(nominal, m, unknown_like(cell));
  REQUIRE(r.still_joints.size() == 1);
  CHECK(r.still_joints.front() == 3);
  MeasurementSet exact = m;
  exact.Q.row(3).setConstant(exact.Q.row(3).mean());
  CHECK(max_target_error(r, exact) < 1e-6);
}

TEST_CASE("the fit's covariance predicts the held-out target error (linearized, 12 repetitions)") {
  const SerialChain nominal = six_axis_arm();
  Rng rng(31);
  double measured = 0, predicted = 0;
  for (int rep = 0; rep < 12; ++rep) {
    const SerialChain truth = perturbed_in_gauge(nominal, rng);
    const SensorCell cell = random_cell(3, TargetKind::Point, 3000, rng);
    const MeasurementSet train =
        measure(truth, cell, sample_configurations(nominal, 60, rng), 0.02, rng);
    const MeasurementSet test =
        measure(truth, cell, sample_configurations(nominal, 200, rng), 0, rng);
    CellIdentificationOptions o;
    o.predict_on = &test;
    const CellIdentificationResult r = identify_with_cell(nominal, train, unknown_like(cell), o);
    const Eigen::VectorXd e =
        target_errors(r.chain.forward_batch(test.Q), test, r.cell).position_mm;
    measured += e.squaredNorm() / double(e.size());
    predicted += r.predicted_rms_mm * r.predicted_rms_mm;
  }
  const double ratio = std::sqrt(measured / predicted);
  CAPTURE(ratio);
  CHECK(ratio > 0.85);
  CHECK(ratio < 1.15);
}

TEST_CASE("a tracker's beam noise model weights each point by its full covariance") {
  // σ along the beam 0.05 mm, across it 0.4 mm per metre of range: 1.2 mm at 3 m.
  BeamNoise beam;
  beam.along_mm = 0.05;
  beam.across_mm_per_m = 0.4;
  const SerialChain nominal = six_axis_arm();
  Rng rng(41);
  double with_model = 0, isotropic = 0, predicted = 0;
  for (int rep = 0; rep < 10; ++rep) {
    const SerialChain truth = perturbed_in_gauge(nominal, rng);
    SensorCell cell = random_cell(3, TargetKind::Point, 3000, rng);
    cell.stations[0].base_from_sensor.t = cell.stations[0].base_from_sensor.t.normalized() * 3000;
    MeasurementSet train = measure(truth, cell, sample_configurations(nominal, 60, rng), 0, rng);
    train.sigma_mm.setZero();
    // The noise drawn here, on the beam's own axes: one range and two angles.
    for (Eigen::Index r = 0; r < train.size(); ++r) {
      const Eigen::Vector3d y = train.Y.col(r).head<3>();
      const Eigen::Vector3d u = y.normalized();
      const Eigen::Vector3d e1 = u.unitOrthogonal(), e2 = u.cross(e1);
      const double range_m = y.norm() / 1000;
      train.Y.col(r).head<3>() +=
          (beam.along_mm + beam.along_mm_per_m * range_m) * rng.normal() * u +
          beam.across_mm_per_m * range_m * (rng.normal() * e1 + rng.normal() * e2);
    }
    const MeasurementSet test =
        measure(truth, cell, sample_configurations(nominal, 200, rng), 0, rng);
    const auto mean_square = [&](const CellIdentificationResult& r) {
      const Eigen::VectorXd e =
          target_errors(r.chain.forward_batch(test.Q), test, r.cell).position_mm;
      return e.squaredNorm() / double(e.size());
    };
    CellIdentificationOptions o;
    o.predict_on = &test;
    SensorCell given = unknown_like(cell);
    const CellIdentificationResult plain = identify_with_cell(nominal, train, given, o);
    given.stations[0].noise = beam;
    const CellIdentificationResult r = identify_with_cell(nominal, train, given, o);
    with_model += mean_square(r);
    isotropic += mean_square(plain);
    predicted += r.predicted_rms_mm * r.predicted_rms_mm;
  }
  const double gain = std::sqrt(isotropic / with_model), ratio = std::sqrt(with_model / predicted);
  CAPTURE(gain);
  CAPTURE(ratio);
  CHECK(gain > 1.5);   // the ranges' precision is used
  CHECK(ratio > 0.8);  // and the covariance predicts the error it leaves
  CHECK(ratio < 1.25);
}

TEST_CASE("two tracker stations and a reflector on the base: every frame recovered") {
  const SerialChain nominal = six_axis_arm();
  Rng rng(41);
  const SerialChain truth = perturbed_in_gauge(nominal, rng);
  SensorCell cell = random_cell(2, TargetKind::Point, 3000, rng);
  SensorStation moved = random_cell(1, TargetKind::Point, 3000, rng).stations.front();
  moved.station = 1;
  cell.stations.push_back(moved);
  Target drift;
  drift.id = 7;
  drift.link = TargetLink::Base;
  drift.offset.t = Eigen::Vector3d(800, -300, 10);
  cell.targets.push_back(drift);
  // The first 40 poses from station 0, the next 40 from station 1; the base reflector
  // once every 5 poses.
  const Eigen::MatrixXd Q = sample_configurations(nominal, 80, rng);
  MeasurementSet m;
  m.source = "two-stations.csv";
  m.Q.resize(6, 0);
  std::vector<Eigen::Vector3d> points;
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    const int station = n < 40 ? 0 : 1;
    const Pose sensor = cell.station(station)->base_from_sensor.inverse();
    for (const Target& t : cell.targets) {
      if (t.link == TargetLink::Base && n % 5 != 0) continue;
      points.push_back(sensor.act(predicted_in_base(t, truth.forward(Q.col(n).data())).t));
      m.Q.conservativeResize(6, m.Q.cols() + 1);
      m.Q.col(m.Q.cols() - 1) = Q.col(n);
      m.target.push_back(t.id);
      m.config.push_back(int(n));
      m.station.push_back(station);
    }
  }
  m.Y.resize(3, Eigen::Index(points.size()));
  for (std::size_t r = 0; r < points.size(); ++r) m.Y.col(Eigen::Index(r)) = points[r];
  m.sigma_mm = m.sigma_deg = Eigen::VectorXd::Zero(m.Y.cols());
  SensorCell start = unknown_like(cell);
  start.target(7)->link = TargetLink::Base;
  const CellIdentificationResult r = identify_with_cell(nominal, m, start);
  CHECK(max_target_error(r, m) < 1e-9);
  for (int s = 0; s < 2; ++s) {
    const Pose& T = r.cell.station(s)->base_from_sensor;
    const Pose& T0 = cell.station(s)->base_from_sensor;
    CHECK((T.t - T0.t).norm() < 1e-9);
    CHECK(Eigen::AngleAxisd(T.R * T0.R.transpose()).angle() < 1e-9);
  }
  for (int id : {0, 1, 7})
    CHECK((r.cell.target(id)->offset.t - cell.target(id)->offset.t).norm() < 1e-9);
}

namespace {

// The arm with lumped compliance and `harmonics` transmission terms, every value drawn:
// compliance products of about 0.005°/(N m) times a kilogram (or 50 g m), harmonics of
// about 0.03°.
SerialChain with_drawn_joint_errors(const SerialChain& chain, int harmonics, Rng& rng) {
  auto e = std::make_shared<JointErrors>(
      zero_joint_errors(chain, {.compliance = ComplianceForm::Lumped, .harmonics = harmonics}));
  for (std::size_t p = 0; p < e->terms.size(); ++p)
    e->values[Eigen::Index(p)] =
        (e->terms[p].compliance() ? (e->terms[p].moment < 0 ? 0.005 : 0.00025) : 0.03) * kDeg *
        rng.normal();
  return chain.with_joint_errors(e);
}

}  // namespace

TEST_CASE("the measurement Jacobian's joint error columns match central differences") {
  Rng rng(51);
  const SerialChain chain =
      with_drawn_joint_errors(perturbed_in_gauge(six_axis_arm(), rng), 2, rng);
  const auto params = identified_parameters(chain, {});
  const SensorCell cell = random_cell(2, TargetKind::Point, 3000, rng);
  const MeasurementSet m = measure(chain, cell, sample_configurations(chain, 4, rng), 0.5, rng);
  const MeasurementLinearization at = linearize_measurements(chain, m, cell, params);
  const double h = 1e-6;
  int columns = 0;
  for (std::size_t c = 0; c < params.size(); ++c) {
    if (params[c].kind != kJointError) continue;
    ++columns;
    Eigen::VectorXd step = Eigen::VectorXd::Zero(at.jacobian.cols());
    step[Eigen::Index(c)] = h;
    const auto [c_plus, cell_plus] = step_measurement_model(chain, cell, params, step);
    const auto [c_minus, cell_minus] = step_measurement_model(chain, cell, params, -step);
    const Eigen::VectorXd numeric = (linearize_measurements(c_plus, m, cell_plus, {}).residual -
                                     linearize_measurements(c_minus, m, cell_minus, {}).residual) /
                                    (2 * h);
    CAPTURE(c);
    CHECK((numeric - at.jacobian.col(Eigen::Index(c))).norm() <= 1e-5 * (1 + numeric.norm()));
  }
  CHECK(columns == int(chain.joint_errors()->terms.size()));
}

TEST_CASE("compliance and harmonics are identified beside the arm and the cell from points") {
  const SerialChain nominal = six_axis_arm();
  Rng rng(53);
  const SerialChain truth = with_drawn_joint_errors(perturbed_in_gauge(nominal, rng), 1, rng);
  const SensorCell cell = random_cell(3, TargetKind::Point, 3000, rng);
  const MeasurementSet m = measure(truth, cell, sample_configurations(nominal, 150, rng), 0, rng);
  const MeasurementSet fresh =
      measure(truth, cell, sample_configurations(nominal, 60, rng), 0, rng);
  CellIdentificationOptions o;
  o.joint_errors = {.compliance = ComplianceForm::Lumped, .harmonics = 1};
  o.joint_error_prior_deg = 0;  // the exact model: nothing to pull the values towards zero
  const CellIdentificationResult r = identify_with_cell(nominal, m, unknown_like(cell), o);
  REQUIRE(r.chain.joint_errors() != nullptr);
  CHECK(r.rejected.empty());
  CHECK(max_target_error(r, m) < 1e-8);
  CHECK(max_target_error(r, fresh) < 1e-7);
  // The joint errors are named in the report.
  CHECK(std::any_of(r.parameters.begin(), r.parameters.end(),
                    [](const ParameterReport& p) { return p.name == "j1 sin q"; }));
  // Without them the same rows leave a residual well above the floor.
  CellIdentificationOptions plain;
  plain.reject_sigma = 0;
  const CellIdentificationResult g = identify_with_cell(nominal, m, unknown_like(cell), plain);
  CHECK(max_target_error(g, fresh) > 0.05);
}

TEST_CASE("the joint error prior bounds the deflections the terms may take") {
  const SerialChain nominal = six_axis_arm();
  Rng rng(55);
  const SerialChain truth = perturbed_in_gauge(nominal, rng);
  const SensorCell cell = random_cell(1, TargetKind::Point, 3000, rng);
  const MeasurementSet m = measure(truth, cell, sample_configurations(nominal, 60, rng), 0.02, rng);
  const Eigen::MatrixXd fresh = sample_configurations(nominal, 200, rng);
  // The largest deflection |δq| [rad] the identified terms give on fresh configurations.
  const auto deflection = [&](double prior_deg) {
    CellIdentificationOptions o;
    o.joint_errors = {.compliance = ComplianceForm::Lumped, .harmonics = 1};
    o.joint_error_prior_deg = prior_deg;
    const SerialChain chain = identify_with_cell(nominal, m, unknown_like(cell), o).chain;
    double largest = 0;
    for (Eigen::Index n = 0; n < fresh.cols(); ++n)
      largest = std::max(
          largest, (chain.joint_angles(fresh.col(n).data()) - fresh.col(n)).cwiseAbs().maxCoeff());
    return largest;
  };
  CHECK(deflection(1e-9) < 1e-9);
  // Without a prior, 60 noisy points (fewer rows than parameters beside the geometry's)
  // give the terms room to fit the noise.
  CHECK(deflection(0) > 1e-5);
}

TEST_CASE("gravity in a levelled sensor's frame reaches the joint errors through the station") {
  const SerialChain nominal = six_axis_arm();
  Rng rng(57);
  const SensorCell cell = random_cell(3, TargetKind::Point, 3000, rng);
  // The tracker stands level; the robot's base is turned every way against it.
  const Eigen::Vector3d in_sensor(0, 0, -9.81);
  const Eigen::Vector3d in_base = cell.stations.front().base_from_sensor.R * in_sensor;
  const SerialChain truth =
      with_drawn_joint_errors(perturbed_in_gauge(nominal, rng).with_gravity(in_base), 0, rng);
  const MeasurementSet m = measure(truth, cell, sample_configurations(nominal, 70, rng), 0, rng);
  const MeasurementSet fresh =
      measure(truth, cell, sample_configurations(nominal, 30, rng), 0, rng);
  CellIdentificationOptions o;
  o.joint_errors = {.compliance = ComplianceForm::Lumped};
  o.joint_error_prior_deg = 0;  // the exact model, noise-free: nothing to reweigh or reject
  o.loss = RobustLoss::None;
  o.reject_sigma = 0;
  SensorCell start = unknown_like(cell);
  start.gravity_in_sensor = in_sensor;
  const CellIdentificationResult r = identify_with_cell(nominal, m, start, o);
  CHECK((r.chain.gravity() - in_base).norm() < 1e-5);
  CHECK(max_target_error(r, fresh) < 1e-7);
  REQUIRE(r.cell.gravity_in_sensor.has_value());
  CHECK(*r.cell.gravity_in_sensor == in_sensor);
  // Taking the base for level instead leaves the compliance with the wrong torques.
  const CellIdentificationResult level = identify_with_cell(nominal, m, unknown_like(cell), o);
  CHECK(max_target_error(level, fresh) > 1e-3);
  // A station the measurements do not have is named.
  start.gravity_station = 4;
  CHECK_THROWS_WITH_AS(identify_with_cell(nominal, m, start, o),
                       doctest::Contains("station 4's frame (gravity_station)"), ConfigError);
}
