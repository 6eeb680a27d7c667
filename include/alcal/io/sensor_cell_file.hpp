#pragma once
// The cell file (TOML): the sensor's frame per station and the targets on the arm.
//   gravity_frame = "sensor"      # base (default: the robot's gravity) | sensor
//   gravity = [0, 0, -9.81]       # m/s² in that station's frame (sensor only; the default)
//   gravity_station = 0           # default: the lowest station measured
//   [sensor]                      # or [[sensor]] tables with station = 0, 1, …
//   xyz_mm = [x, y, z]            # p_base = R·p_sensor + t
//   quat_wxyz = [w, x, y, z]
//   state = "unknown"             # known | unknown | prior
//   sigma_mm = 1.0                # a prior's σ
//   sigma_deg = 0.1
//   [[target]]
//   id = 0
//   kind = "point"                # point | pose
//   link = "tip"                  # tip | base
//   offset_mm = [x, y, z]         # in the link's frame
//   quat_wxyz = [w, x, y, z]      # pose targets
//   state = "unknown"
// Identification writes it back with the identified values, state known, and per block
// `identification` (identified | unidentifiable | given) and std_mm / std_deg.
#include <string>

#include "alcal/measure/cell.hpp"

namespace alcal {

// Throws ConfigError naming the file, line and field for a malformed file, an unknown
// key, a bad state, kind or link, a non-finite value, a quaternion of zero length, or a
// station or target id given twice.
SensorCell parse_sensor_cell(const std::string& text, const std::string& source);
SensorCell load_sensor_cell(const std::string& path);

// The TOML text of `cell` (%.17g: it reads back to the same cell); `header` becomes
// leading comment lines.
std::string format_sensor_cell(const SensorCell& cell, const std::string& header = "");

}  // namespace alcal
