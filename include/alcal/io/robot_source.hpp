#pragma once
// A robot file chosen by its extension, as every front end (the CLI, the Python module)
// takes one: a URDF file (.urdf) with the chain between two of its links, anything else
// a TOML DH table (robot_file.hpp), no file at all the embedded iCub right arm. The URDF
// file is kept beside the chain so that a calibrated chain can be written back into it.
#include <optional>
#include <string>
#include <vector>

#include "alcal/io/urdf_robot.hpp"
#include "alcal/kinematics/dh_chain.hpp"

namespace alcal {

// True for a path ending in ".urdf".
bool is_urdf_file(const std::string& path);

struct RobotSource {
  DhChain chain;
  std::optional<UrdfRobot> urdf;  // the file as read, for a URDF robot
};

// Loads `path` (empty: the embedded arm); `links` chooses a URDF file's chain (base_link,
// tip_link). Configurations are joint angles wherever robots are used from files (CSV
// columns and arrays in degrees), so a prismatic joint on the chain is an error.
// Throws ConfigError naming the file (and the link or joint) for base_link or tip_link
// given with a robot that is not a URDF file, a prismatic joint, and whatever
// load_robot and load_urdf reject; FileError for a file that cannot be read.
RobotSource load_robot_source(const std::string& path, const UrdfOptions& links = {});

// Per chain link the name reports use: for a URDF robot its moving joint (the tool link:
// "tool"), otherwise "link<i>".
std::vector<std::string> link_names(const RobotSource& robot);
// The URDF joint names of the active joints (empty for a TOML robot).
std::vector<std::string> joint_names(const RobotSource& robot);

// `chain` (a chain with `from`'s links, e.g. identified or perturbed from it) as the
// text of the robot file `out_path` names by its extension: for a .urdf, `from`'s URDF
// file with its joint origins rewritten (urdf_with_chain); otherwise a TOML DH table.
// Throws ConfigError naming out_path for a .urdf when `from` is not a URDF robot, and
// when a chain with origin links is to become a TOML table.
std::string robot_source_text(const RobotSource& from, const DhChain& chain,
                              const std::string& out_path);

}  // namespace alcal
