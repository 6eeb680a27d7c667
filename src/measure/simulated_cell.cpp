#include "alcal/measure/simulated_cell.hpp"

#include <Eigen/Geometry>

#include "alcal/core/error.hpp"

namespace alcal {

MeasurementSet simulate_measurements(const TrueRobot& truth, const Eigen::MatrixXd& Q,
                                     const SensorCell& cell, const MeasurementNoise& noise,
                                     Rng& rng) {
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
  return m;
}

}  // namespace alcal
