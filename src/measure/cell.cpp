#include "alcal/measure/cell.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "alcal/core/error.hpp"

namespace alcal {

const char* block_state_name(BlockState state) {
  switch (state) {
    case BlockState::Known:
      return "known";
    case BlockState::Unknown:
      return "unknown";
    default:
      return "prior";
  }
}

const SensorStation* SensorCell::station(int id) const {
  for (const auto& s : stations)
    if (s.station == id) return &s;
  return nullptr;
}
SensorStation* SensorCell::station(int id) {
  return const_cast<SensorStation*>(std::as_const(*this).station(id));
}
const Target* SensorCell::target(int id) const {
  for (const auto& t : targets)
    if (t.id == id) return &t;
  return nullptr;
}
Target* SensorCell::target(int id) { return const_cast<Target*>(std::as_const(*this).target(id)); }

double BeamNoise::along_variance(double range_mm) const {
  const double s = along_mm + along_mm_per_m * range_mm * 1e-3;
  return s * s;
}

double BeamNoise::across_variance(double range_mm) const {
  const double s = across_mm_per_m * range_mm * 1e-3;
  return s * s;
}

double BeamNoise::mean_variance(double range_mm) const {
  return (along_variance(range_mm) + 2 * across_variance(range_mm)) / 3;
}

Eigen::Matrix3d BeamNoise::whitening(const Eigen::Vector3d& point,
                                     double isotropic_variance) const {
  const double range = point.norm();
  const Eigen::Vector3d u = range > 0 ? Eigen::Vector3d(point / range) : Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d along = u * u.transpose();
  const double floor = 1e-12;
  return along / std::sqrt(std::max(along_variance(range) + isotropic_variance, floor)) +
         (Eigen::Matrix3d::Identity() - along) /
             std::sqrt(std::max(across_variance(range) + isotropic_variance, floor));
}

void BeamNoise::validate() const {
  const std::pair<const char*, double> fields[] = {{"noise_along_mm", along_mm},
                                                   {"noise_along_mm_per_m", along_mm_per_m},
                                                   {"noise_across_mm_per_m", across_mm_per_m}};
  for (const auto& [name, v] : fields)
    if (!(v >= 0 && std::isfinite(v)))
      throw FieldError(name, " = " + std::to_string(v) + "; must be >= 0");
}

SensorCell unknown_cell(const MeasurementSet& m) { return complete_cell({}, m, "the cell"); }

SensorCell complete_cell(SensorCell cell, const MeasurementSet& m, const std::string& cell_source) {
  for (Eigen::Index r = 0; r < m.size(); ++r) {
    const int s = m.station[std::size_t(r)], t = m.target[std::size_t(r)];
    if (!cell.station(s)) {
      SensorStation station;
      station.station = s;
      cell.stations.push_back(station);
    }
    if (const Target* known = cell.target(t)) {
      if (known->kind != m.kind)
        throw ConfigError(cell_source + ": target " + std::to_string(t) + " is a " +
                          target_kind_name(known->kind) + " target, but " + m.source +
                          " measures " + target_kind_name(m.kind) + "s");
    } else {
      Target target;
      target.id = t;
      target.kind = m.kind;
      cell.targets.push_back(target);
    }
  }
  std::sort(cell.stations.begin(), cell.stations.end(),
            [](const auto& a, const auto& b) { return a.station < b.station; });
  std::sort(cell.targets.begin(), cell.targets.end(),
            [](const auto& a, const auto& b) { return a.id < b.id; });
  return cell;
}

Pose measured_in_base(const SensorCell& cell, const MeasurementSet& m, Eigen::Index r) {
  const SensorStation* s = cell.station(m.station[std::size_t(r)]);
  if (!s)
    throw ConfigError(m.where(r) + ": station " + std::to_string(m.station[std::size_t(r)]) +
                      " is not in the cell");
  Pose y;
  y.t = m.Y.col(r).head<3>();
  if (m.kind == TargetKind::Pose) y.R = rotation_from_quaternion(m.Y.col(r).tail<4>());
  return s->base_from_sensor.compose(y);
}

Pose predicted_in_base(const Target& t, const Pose& tip) {
  return t.link == TargetLink::Base ? t.offset : tip.compose(t.offset);
}

}  // namespace alcal
