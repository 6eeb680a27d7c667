#pragma once
// The cell: what lies outside the arm. Each sensor station's frame T_base_sensor (maps
// sensor coordinates into the robot's base frame, p_base = R·p_sensor + t) and each
// target's offset on its link (the tip, or the base for a reflector watching the
// tracker's drift). Each block is known, unknown (identified with the arm) or a prior
// (a value with a standard deviation).
#include <optional>
#include <string>
#include <vector>

#include "alcal/kinematics/pose.hpp"
#include "alcal/measure/measurement.hpp"

namespace alcal {

enum class BlockState : std::uint8_t { Known, Unknown, Prior };
const char* block_state_name(BlockState state);

// What identification made of a block, for the cell it writes back.
enum class BlockOutcome : std::uint8_t { Given, Identified, Unidentifiable };

// A laser tracker's noise, for weighting its rows: it measures a range along its beam and
// two angles, so its error is an ellipsoid about the beam from the station's origin to the
// point: σ along it along_mm + along_mm_per_m · range, σ across it across_mm_per_m ·
// range (range in m). None: the rows' σ is the same on every axis.
struct BeamNoise {
  double along_mm = 0, along_mm_per_m = 0, across_mm_per_m = 0;
  bool any() const { return along_mm > 0 || along_mm_per_m > 0 || across_mm_per_m > 0; }
  // σ² along and across the beam at a point `range_mm` from the station [mm²].
  double along_variance(double range_mm) const;
  double across_variance(double range_mm) const;
  double mean_variance(double range_mm) const;  // of the three axes
  // Σ^(-1/2) of a point measured at `point` (the station's frame [mm]): Σ = σ_a² u uᵀ +
  // σ_c² (I − u uᵀ) + isotropic·I, u the beam's direction (z at the station's origin).
  Eigen::Matrix3d whitening(const Eigen::Vector3d& point, double isotropic_variance) const;
  void validate() const;  // throws FieldError naming the field
  bool operator==(const BeamNoise&) const = default;
};

struct SensorStation {
  int station = 0;
  Pose base_from_sensor;
  BlockState state = BlockState::Unknown;
  double sigma_mm = 0, sigma_deg = 0;  // of a prior
  BeamNoise noise;                     // of the points it measures
  // After identification: the standard deviations of the translation [mm] and of the
  // rotation about the base axes [deg].
  BlockOutcome outcome = BlockOutcome::Given;
  Eigen::Vector3d std_mm = Eigen::Vector3d::Zero(), std_deg = Eigen::Vector3d::Zero();
};

enum class TargetLink : std::uint8_t { Tip, Base };

struct Target {
  int id = 0;
  TargetKind kind = TargetKind::Point;
  TargetLink link = TargetLink::Tip;
  Pose offset;  // in the link's frame; a point target uses the translation only
  BlockState state = BlockState::Unknown;
  double sigma_mm = 0, sigma_deg = 0;  // of a prior
  BlockOutcome outcome = BlockOutcome::Given;
  Eigen::Vector3d std_mm = Eigen::Vector3d::Zero(), std_deg = Eigen::Vector3d::Zero();
};

struct SensorCell {
  std::vector<SensorStation> stations;
  std::vector<Target> targets;
  // Gravity given in a station's own frame (a levelled tracker: 0, 0, -9.81 m/s²) rather
  // than in the robot's base frame. Identification with joint errors turns it into the base
  // frame through that station's estimated rotation; it is never identified itself.
  // Unset: the robot's own gravity. gravity_station -1: the lowest station measured.
  std::optional<Eigen::Vector3d> gravity_in_sensor;
  int gravity_station = -1;

  const SensorStation* station(int id) const;
  const Target* target(int id) const;
  SensorStation* station(int id);
  Target* target(int id);
};

// The cell a measurement set needs when the user gives none: every station and target
// it uses unknown, at the identity and the tip's origin.
SensorCell unknown_cell(const MeasurementSet& m);

// `cell` with a block added, unknown, for every station and target of `m` it lacks.
// Throws ConfigError naming `cell_source` for a target whose kind is not the file's.
SensorCell complete_cell(SensorCell cell, const MeasurementSet& m, const std::string& cell_source);

// The base-frame position (and rotation) where `cell` says target row r of `m` is
// measured: the station's frame applied to the observation.
Pose measured_in_base(const SensorCell& cell, const MeasurementSet& m, Eigen::Index r);

// Where the model puts target `t` in the base frame when its link's frame is `tip`
// (ignored for a target on the base).
Pose predicted_in_base(const Target& t, const Pose& tip);

}  // namespace alcal
