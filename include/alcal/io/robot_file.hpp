#pragma once
// Robot descriptions in TOML (lengths in mm, angles in degrees):
//   name = "icub_right_arm"
//   base = [[r00,r01,r02,x], [r10,r11,r12,y], [r20,r21,r22,z], [0,0,0,1]]   # optional
//   [[link]]
//   a = 32.0; d = 0.0; alpha = 90.0; offset = 0.0
//   fixed = 0.0              # a link held at a value, or
//   min = -94.5; max = 9.4   # an active joint with limits
//   gravity = [0, 0, -9.81]  # optional: gravity in the frame of the poses [m/s^2]
//   [joint_errors]           # optional: identified joint errors (joint_errors.hpp)
//   compliance = "lumped"; harmonics = 2
//   [[joint_errors.term]]    # one per term, in order: name = "j0 sin q"; value = 1e-4
#include <string>

#include "alcal/kinematics/dh_chain.hpp"

namespace alcal {

// Parses a robot description; `source` names the file in errors, which also name the
// link index and the field (missing, mistyped, non-finite, min > max, both or neither
// of fixed/min-max, a base that is not a rigid transform, no active joint).
DhChain parse_robot(const std::string& toml_text, const std::string& source);
DhChain load_robot(const std::string& path);

// The embedded default: data/icub_right_arm.toml compiled into the library.
DhChain default_robot();
const char* default_robot_toml();

// Writes a chain of DH links back as a robot description (%.17g, so it round-trips);
// throws ConfigError for a chain with origin links (from URDF).
std::string robot_to_toml(const DhChain& chain);

}  // namespace alcal
