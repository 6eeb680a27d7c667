#pragma once
// The measurement CSV: one row per target per configuration, in the sensor's frame.
//   q0,…,q{n-1},target,x,y,z                 point targets
//   q0,…,q{n-1},target,x,y,z,qw,qx,qy,qz     pose targets
// Angles in degrees; lengths in mm unless a length unit is given. Optional columns:
// config (rows of one configuration; without it consecutive rows with the same joint
// values form one), station, sigma_mm, sigma_deg, time_s. The joint columns may be named
// by the robot's joints instead of q0…; columns of no meaning here are left unread and
// listed. Without `target` every row is target 0.
#include <string>
#include <vector>

#include "alcal/measure/measurement.hpp"

namespace alcal {

struct MeasurementReadOptions {
  int dof = 0;                           // joints the robot has
  std::vector<std::string> joint_names;  // accepted instead of q0… (empty: q0… only)
  double length_scale = 1;               // mm per file unit (1 mm, 1000 m, 25.4 in)
};

// mm per unit for "mm", "m", "in"; ConfigError naming the value otherwise.
double length_unit_scale(const std::string& unit);

struct MeasurementFile {
  MeasurementSet set;
  std::vector<std::string> unused_columns;
};

// Throws FileError naming the file, line and column for a missing column, a wrong joint
// count, a non-numeric or non-finite value, a negative or fractional id, a quaternion
// that is not of unit length (within 1e-3), a negative σ, or an empty file.
MeasurementFile parse_measurements(const std::string& text, const std::string& source,
                                   const MeasurementReadOptions& options);
MeasurementFile read_measurements(const std::string& path, const MeasurementReadOptions& options);

// The CSV text of `m` (mm, degrees), with config, station and σ columns.
std::string format_measurements(const MeasurementSet& m);

// Configurations picked from a log: columns config, q0..q{n-1} [deg], one row per id
// (Q: dof × ids.size() [rad], in the same order).
std::string format_picked_configurations(const std::vector<int>& ids, const Eigen::MatrixXd& Q);

}  // namespace alcal
