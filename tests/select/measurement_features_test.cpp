#include "alcal/select/measurement_features.hpp"

#include <doctest/doctest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "alcal/core/rng.hpp"
#include "alcal/core/units.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/measure/cell_identification.hpp"
#include "alcal/select/jacobian_features.hpp"
#include "alcal/select/selector.hpp"
#include "six_axis_arm.hpp"

using namespace alcal;

namespace {

// One station and the targets at `offsets` on the tip, every block known.
SensorCell known_cell(TargetKind kind, const std::vector<Eigen::Vector3d>& offsets) {
  SensorCell cell;
  SensorStation st;
  st.state = BlockState::Known;
  cell.stations.push_back(st);
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    Target t;
    t.id = int(i);
    t.kind = kind;
    t.offset.t = offsets[i];
    t.state = BlockState::Known;
    cell.targets.push_back(t);
  }
  return cell;
}

MeasurementDesign design_of(const SerialChain& chain, const SensorCell& cell) {
  MeasurementDesign d;
  d.chain = &chain;
  d.cell = &cell;
  d.kind = cell.targets.front().kind;
  for (const Target& t : cell.targets) d.targets.push_back(t.id);
  d.position_sigma_mm = 0.1;
  d.rotation_sigma_rad = 0.05 * kPi / 180;
  return d;
}

// Every target of `cell` measured at each configuration of Q, with noise σ per axis.
MeasurementSet feature_test_rows(const SerialChain& chain, const SensorCell& cell,
                                 const Eigen::MatrixXd& Q, double sigma, Rng& rng) {
  MeasurementSet m;
  m.kind = TargetKind::Point;
  m.source = "simulated";
  const Eigen::Index T = Eigen::Index(cell.targets.size());
  m.Q.resize(Q.rows(), Q.cols() * T);
  m.Y.resize(3, Q.cols() * T);
  const Pose sensor = cell.stations.front().base_from_sensor.inverse();
  for (Eigen::Index n = 0; n < Q.cols(); ++n)
    for (Eigen::Index t = 0; t < T; ++t) {
      const Eigen::Index r = T * n + t;
      const Target& target = cell.targets[std::size_t(t)];
      m.Q.col(r) = Q.col(n);
      m.Y.col(r) = sensor.compose(predicted_in_base(target, chain.forward(Q.col(n).data()))).t +
                   sigma * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
      m.target.push_back(target.id);
      m.config.push_back(int(n));
      m.station.push_back(0);
      m.line.push_back(int(r) + 2);
    }
  m.sigma_mm.setZero(m.size());
  m.sigma_deg.setZero(m.size());
  return m;
}

Eigen::MatrixXd gram(const BlockFeatures& f) { return f.Phi * f.Phi.transpose(); }

}  // namespace

TEST_CASE("a pose target at the tip of a known identity cell has the pose Jacobian's features") {
  const SerialChain chain = test::six_axis_origin_arm();
  Rng rng(3);
  const Eigen::MatrixXd basis = sample_configurations(chain, 60, rng);
  const Eigen::MatrixXd C = sample_configurations(chain, 30, rng);
  const SensorCell cell = known_cell(TargetKind::Pose, {Eigen::Vector3d::Zero()});
  const MeasurementDesign d = design_of(chain, cell);
  const MeasurementFeatures mf(d, basis);
  JacobianFeatureOptions jo;
  jo.position_sigma_mm = d.position_sigma_mm;
  jo.rotation_sigma_rad = d.rotation_sigma_rad;
  const JacobianFeatures jf(chain, basis, jo);
  REQUIRE(mf.rank() == jf.rank());
  CHECK(mf.rows_per_configuration() == 6);
  // The same subspace in another orthonormal basis: every inner product agrees.
  const Eigen::MatrixXd Gm = gram(mf.features(C)), Gj = gram(jf.features(C));
  CHECK((Gm - Gj).norm() <= 1e-9 * Gj.norm());

  // So D-optimal picks agree, whichever model the selector linearizes.
  SelectorOptions so;
  so.method = Method::MaxDet;
  Pool by_pose(C), by_measurement(C);
  SelectionInputs pose_in, measurement_in;
  pose_in.kinematics = &chain;
  measurement_in.measurements = &d;
  Rng r1(1), r2(1);
  const Selection a = select_from_pool(so, by_pose, pose_in, 8, r1);
  const Selection b = select_from_pool(so, by_measurement, measurement_in, 8, r2);
  CHECK(a.indices == b.indices);
}

TEST_CASE("three point targets on the tool carry the orientation that one point cannot") {
  const SerialChain chain = test::six_axis_origin_arm();
  Rng rng(4);
  const Eigen::MatrixXd basis = sample_configurations(chain, 60, rng);
  const SensorCell pose = known_cell(TargetKind::Pose, {Eigen::Vector3d::Zero()});
  const SensorCell one = known_cell(TargetKind::Point, {Eigen::Vector3d(0, 0, 0)});
  const SensorCell three =
      known_cell(TargetKind::Point, {{60, 0, 20}, {-30, 50, 20}, {-30, -50, 20}});
  const Eigen::Index r_pose = MeasurementFeatures(design_of(chain, pose), basis).rank();
  const Eigen::Index r_one = MeasurementFeatures(design_of(chain, one), basis).rank();
  const Eigen::Index r_three = MeasurementFeatures(design_of(chain, three), basis).rank();
  CHECK(r_three == r_pose);
  // The tool's rotation about axes through the one point moves no measured row.
  CHECK(r_one < r_pose);
  CHECK(MeasurementFeatures(design_of(chain, three), basis).rows_per_configuration() == 9);
}

TEST_CASE("with the cell unknown, the features span what identification estimates") {
  const SerialChain chain = test::six_axis_origin_arm();
  Rng rng(6);
  const Eigen::MatrixXd basis = sample_configurations(chain, 80, rng);
  SensorCell cell = known_cell(TargetKind::Point, {{60, 0, 20}, {-30, 50, 20}, {-30, -50, 20}});
  cell.stations.front().base_from_sensor.t = Eigen::Vector3d(3000, -500, 800);
  cell.stations.front().state = BlockState::Unknown;
  for (Target& t : cell.targets) t.state = BlockState::Unknown;
  // Identification holds the gauge by its own rules (cell_identification.hpp); the
  // features find it as the Jacobian's null space. Both must leave the same rank.
  const MeasurementSet m = feature_test_rows(chain, cell, basis, 0, rng);
  const CellIdentificationResult fit = identify_with_cell(chain, m, cell);
  CHECK(MeasurementFeatures(design_of(chain, cell), basis).rank() == fit.observability.rank);
}

TEST_CASE("the lack of fit of noisy target rows at the true arm and cell is about 1") {
  const SerialChain chain = test::six_axis_origin_arm();
  Rng rng(8);
  SensorCell cell = known_cell(TargetKind::Point, {{60, 0, 20}, {-30, 50, 20}});
  cell.stations.front().base_from_sensor.t = Eigen::Vector3d(2500, 300, -200);
  const Eigen::MatrixXd Q = sample_configurations(chain, 400, rng);
  const double sigma = 0.05;
  const MeasurementSet m = feature_test_rows(chain, cell, Q, sigma, rng);
  MeasurementDesign d = design_of(chain, cell);
  d.measured = &m;
  d.position_sigma_mm = sigma;
  const LackOfFit at_noise = measurement_lack_of_fit(d, 0);
  CHECK(at_noise.degrees_of_freedom == doctest::Approx(2400));
  CHECK(std::abs(at_noise.position - 1) < 3 * std::sqrt(2.0 / 2400));
  CHECK(plan_robust_design(at_noise).regime == DesignRegime::Parametric);
  // Ten times the noise the rows were measured with: far above it.
  d.position_sigma_mm = sigma / 10;
  CHECK(plan_robust_design(measurement_lack_of_fit(d, 0)).regime == DesignRegime::Robust);
  d.measured = nullptr;
  CHECK(std::isnan(measurement_lack_of_fit(d, 0).position));
}

TEST_CASE("a tracker's beam noise whitens each point's rows by its own covariance") {
  const SerialChain chain = test::six_axis_origin_arm();
  Rng rng(9);
  const Eigen::MatrixXd basis = sample_configurations(chain, 60, rng);
  const Eigen::MatrixXd C = sample_configurations(chain, 12, rng);
  SensorCell cell = known_cell(TargetKind::Point, {{60, 0, 20}, {-30, 50, 20}, {-30, -50, 20}});
  SensorStation& st = cell.stations.front();
  st.base_from_sensor.t = Eigen::Vector3d(2500, -400, 700);
  st.base_from_sensor.R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  st.state = BlockState::Unknown;  // its columns count
  MeasurementDesign plain = design_of(chain, cell);
  plain.position_sigma_mm = 1;  // the unwhitened Jacobian
  const BlockFeatures F = MeasurementFeatures(plain, basis).features(C);
  SensorCell beam_cell = cell;
  beam_cell.stations.front().noise = {0.005, 0, 0.4};  // 60:1 at 3 m
  MeasurementDesign beam = design_of(chain, beam_cell);
  beam.position_sigma_mm = 1e-6;  // below the beam model: no isotropic part
  const BlockFeatures G = MeasurementFeatures(beam, basis).features(C);
  REQUIRE(G.Phi.rows() == F.Phi.rows());
  // Independently: Σ^(-1/2) from the eigen decomposition of each point's covariance in the
  // sensor frame, applied to the base-frame rows rotated into it.
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(F.Phi.rows(), F.Phi.rows());
  const Pose sensor_from_base = st.base_from_sensor.inverse();
  for (Eigen::Index c = 0; c < C.cols(); ++c) {
    const Pose tip = chain.forward(C.col(c).data());
    for (Eigen::Index t = 0; t < 3; ++t) {
      const Eigen::Vector3d y =
          sensor_from_base.compose(predicted_in_base(cell.targets[std::size_t(t)], tip)).t;
      const double range_m = y.norm() * 1e-3;
      const Eigen::Vector3d u = y.normalized();
      const Eigen::Matrix3d sigma =
          0.005 * 0.005 * u * u.transpose() +
          std::pow(0.4 * range_m, 2) * (Eigen::Matrix3d::Identity() - u * u.transpose());
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(sigma);
      const Eigen::Matrix3d inv_sqrt = eig.eigenvectors() *
                                       eig.eigenvalues().cwiseInverse().cwiseSqrt().asDiagonal() *
                                       eig.eigenvectors().transpose();
      W.block<3, 3>(9 * c + 3 * t, 9 * c + 3 * t) = inv_sqrt * st.base_from_sensor.R.transpose();
    }
  }
  const Eigen::MatrixXd expected = W * gram(F) * W.transpose();
  CHECK((gram(G) - expected).norm() <= 1e-8 * expected.norm());
  // And not the isotropic weighting of the same total σ: the beam's shape changes the
  // information the configurations carry (its spectrum, which no rotation of the rows or
  // of the basis changes).
  auto spectrum = [](const BlockFeatures& f) {
    const Eigen::MatrixXd info = f.Phi.transpose() * f.Phi;
    const Eigen::VectorXd e = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(info).eigenvalues();
    return Eigen::VectorXd(e / e.sum());
  };
  MeasurementDesign iso = design_of(chain, cell);
  iso.position_sigma_mm = 0.4 * 3;
  const Eigen::VectorXd s_iso = spectrum(MeasurementFeatures(iso, basis).features(C));
  CHECK((spectrum(G) - s_iso).norm() > 0.05 * s_iso.norm());
  // A fit that leaves far more than the beam's noise (a model error) weighs every axis
  // alike again, as identification then does.
  beam.unexplained_mm = 100;
  const Eigen::VectorXd s_fit = spectrum(MeasurementFeatures(beam, basis).features(C));
  CHECK((s_fit - s_iso).norm() < 1e-3 * s_iso.norm());
}
