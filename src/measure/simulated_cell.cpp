#include "alcal/measure/simulated_cell.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "alcal/core/error.hpp"

namespace alcal {

void SensorNoise::validate() const {
  alcal::validate(isotropic);
  const std::pair<const char*, double> fields[] = {{"along_mm", along_mm},
                                                   {"along_mm_per_m", along_mm_per_m},
                                                   {"across_mm_per_m", across_mm_per_m},
                                                   {"gross_mm", gross_mm}};
  for (const auto& [name, value] : fields)
    if (!(value >= 0) || !std::isfinite(value))
      throw ConfigError(std::string(name) + " = " + std::to_string(value) + "; must be >= 0");
  if (!(lost_fraction >= 0 && lost_fraction < 1))
    throw ConfigError("lost_fraction = " + std::to_string(lost_fraction) + "; must be in [0, 1)");
  if (!(gross_fraction >= 0 && gross_fraction <= 1))
    throw ConfigError("gross_fraction = " + std::to_string(gross_fraction) + "; must be in [0, 1]");
}

MeasurementSet simulate_measurements(const TrueRobot& truth, const Eigen::MatrixXd& Q,
                                     const SensorCell& cell, const MeasurementNoise& noise,
                                     Rng& rng) {
  SensorNoise n;
  n.isotropic = noise;
  return simulate_measurements(truth, Q, cell, n, rng);
}

MeasurementSet simulate_measurements(const TrueRobot& truth, const Eigen::MatrixXd& Q,
                                     const SensorCell& cell, const SensorNoise& sensor, Rng& rng) {
  sensor.validate();
  const MeasurementNoise& noise = sensor.isotropic;
  const bool tracker =
      sensor.along_mm > 0 || sensor.along_mm_per_m > 0 || sensor.across_mm_per_m > 0;
  if (cell.stations.empty() || cell.targets.empty())
    throw ConfigError("a simulated cell needs a sensor and a target");
  const TargetKind kind = cell.targets.front().kind;
  for (const Target& t : cell.targets)
    if (t.kind != kind) throw ConfigError("one measurement file holds one target kind");
  const SensorStation& station = cell.stations.front();
  const Pose sensor_from_base = station.base_from_sensor.inverse();
  const Eigen::MatrixXd tips = truth.poses(Q);
  MeasurementSet m;
  m.kind = kind;
  const Eigen::Index M = Q.cols() * Eigen::Index(cell.targets.size());
  m.Q.resize(Q.rows(), M);
  m.Y.resize(kind == TargetKind::Pose ? 7 : 3, M);
  m.sigma_mm = Eigen::VectorXd::Constant(M, noise.position_mm);
  m.sigma_deg = Eigen::VectorXd::Constant(M, noise.rotation_deg);
  std::vector<std::uint8_t> lost(std::size_t(M), 0);
  Eigen::Index r = 0;
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    Pose tip;
    tip.t = tips.col(n).head<3>();
    tip.R = rotation_from_quaternion(tips.col(n).tail<4>());
    for (const Target& t : cell.targets) {
      Pose y = sensor_from_base.compose(predicted_in_base(t, tip));
      for (int a = 0; a < 3; ++a) y.t[a] += noise.position_mm * rng.normal();
      Eigen::Vector3d w;
      for (int a = 0; a < 3; ++a)
        w[a] = noise.rotation_deg * 3.14159265358979323846 / 180 * rng.normal();
      if (w.norm() > 0) y.R = y.R * Eigen::AngleAxisd(w.norm(), w / w.norm()).toRotationMatrix();
      if (tracker) {  // the beam's ellipsoid: the sensor sits at its frame's origin
        const double range_m = y.t.norm() / 1000;
        const double along = sensor.along_mm + sensor.along_mm_per_m * range_m;
        const double across = sensor.across_mm_per_m * range_m;
        const Eigen::Vector3d u =
            y.t.norm() > 0 ? Eigen::Vector3d(y.t.normalized()) : Eigen::Vector3d::UnitZ();
        const Eigen::Vector3d e1 = u.unitOrthogonal(), e2 = u.cross(e1);
        const double a = rng.normal(), b = rng.normal(), c = rng.normal();
        y.t += along * a * u + across * (b * e1 + c * e2);
        m.sigma_mm[r] = std::sqrt(noise.position_mm * noise.position_mm +
                                  (along * along + 2 * across * across) / 3);
      }
      if (sensor.lost_fraction > 0) lost[std::size_t(r)] = rng.uniform() < sensor.lost_fraction;
      if (sensor.gross_fraction > 0 && rng.uniform() < sensor.gross_fraction) {
        const Eigen::Vector3d d(rng.normal(), rng.normal(), rng.normal());
        y.t += sensor.gross_mm * d.normalized();
      }
      m.Q.col(r) = Q.col(n);
      m.Y.col(r).head<3>() = y.t;
      if (kind == TargetKind::Pose) m.Y.col(r).tail<4>() = quaternion_from_rotation(y.R);
      m.target.push_back(t.id);
      m.config.push_back(int(n));
      m.station.push_back(station.station);
      ++r;
    }
  }
  m.source = "simulated";
  if (sensor.lost_fraction == 0) return m;
  std::vector<Eigen::Index> kept;
  for (Eigen::Index k = 0; k < M; ++k)
    if (!lost[std::size_t(k)]) kept.push_back(k);
  MeasurementSet out = measurement_rows(m, kept);
  out.source = m.source;
  return out;
}

}  // namespace alcal
