#include "alcal/measure/simulated_cell.hpp"

#include <doctest/doctest.h>

#include <cmath>

#include "alcal/core/error.hpp"
#include "alcal/core/units.hpp"

using namespace alcal;

namespace {

// One revolute joint that does not move the tip: every row measures the same point.
SerialChain still_point_arm() {
  ChainLink l;
  l.min = -0.1;
  l.max = 0.1;
  return SerialChain({l});
}

// A sensor 4 m from a reflector at the tip, along the sensor's own x axis.
SensorCell far_sensor_cell() {
  SensorCell cell;
  SensorStation st;
  st.base_from_sensor.t = Eigen::Vector3d(-4000, 0, 0);
  cell.stations.push_back(st);
  Target t;
  cell.targets.push_back(t);
  return cell;
}

}  // namespace

TEST_CASE("a tracker's noise is an ellipsoid: along the beam and across it, growing with range") {
  const SerialChain arm = still_point_arm();
  const SensorCell cell = far_sensor_cell();
  SensorNoise noise;
  noise.along_mm = 0.01;
  noise.along_mm_per_m = 0.005;   // 0.01 + 4 · 0.005 = 0.03 mm along the beam at 4 m
  noise.across_mm_per_m = 0.002;  // 0.008 mm across it
  const int n = 20000;
  Rng rng(5);
  const MeasurementSet m =
      simulate_measurements(arm, Eigen::MatrixXd::Zero(1, n), cell, noise, rng);
  REQUIRE(m.size() == n);
  // The true point is (4000, 0, 0) in the sensor frame: x is along the beam.
  const Eigen::VectorXd e_along = m.Y.row(0).transpose().array() - 4000;
  const double var_along = e_along.squaredNorm() / n;
  const double var_across = (m.Y.row(1).squaredNorm() + m.Y.row(2).squaredNorm()) / (2.0 * n);
  // Each variance estimate within 5 % (its standard error is 1 % for 20000 draws).
  CHECK(var_along == doctest::Approx(0.03 * 0.03).epsilon(0.05));
  CHECK(var_across == doctest::Approx(0.008 * 0.008).epsilon(0.05));
  // The row's σ is the isotropic equivalent: the root of the mean variance per axis.
  CHECK(m.sigma_mm[0] == doctest::Approx(std::sqrt((0.03 * 0.03 + 2 * 0.008 * 0.008) / 3)));
}

TEST_CASE("a simulated sensor loses rows and makes gross errors at the rates asked") {
  const SerialChain arm = still_point_arm();
  SensorNoise noise;
  noise.lost_fraction = 0.1;
  noise.gross_fraction = 0.05;
  noise.gross_mm = 3;
  const int n = 20000;
  Rng rng(6);
  const MeasurementSet m =
      simulate_measurements(arm, Eigen::MatrixXd::Zero(1, n), far_sensor_cell(), noise, rng);
  CHECK(double(m.size()) / n == doctest::Approx(0.9).epsilon(0.02));
  int gross = 0;
  for (Eigen::Index r = 0; r < m.size(); ++r) {
    const double e = (m.Y.col(r) - Eigen::Vector3d(4000, 0, 0)).norm();
    CHECK((e < 1e-9 || std::abs(e - 3) < 1e-9));
    gross += e > 1;
  }
  CHECK(double(gross) / double(m.size()) == doctest::Approx(0.05).epsilon(0.1));
  // Each kept row keeps its configuration id: the lost ones leave gaps.
  CHECK(m.config.back() >= int(m.size()) - 1);
  noise.lost_fraction = 1;
  CHECK_THROWS_AS(
      simulate_measurements(arm, Eigen::MatrixXd::Zero(1, 3), far_sensor_cell(), noise, rng),
      ConfigError);
}

TEST_CASE("isotropic sensor noise alone draws what the pose-noise overload draws") {
  const SerialChain arm = still_point_arm();
  MeasurementNoise iso;
  iso.position_mm = 0.05;
  SensorNoise sensor;
  sensor.isotropic = iso;
  Rng a(9), b(9);
  const MeasurementSet x =
      simulate_measurements(arm, Eigen::MatrixXd::Zero(1, 50), far_sensor_cell(), iso, a);
  const MeasurementSet y =
      simulate_measurements(arm, Eigen::MatrixXd::Zero(1, 50), far_sensor_cell(), sensor, b);
  CHECK(x.Y == y.Y);
  CHECK(x.sigma_mm == y.sigma_mm);
}
