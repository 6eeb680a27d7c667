#pragma once
// Serial chains from URDF files (read with urdfdom, the parser ROS uses) and the
// calibrated chain written back into the same file.
//
// The chain runs from a base link to a tip link. Every joint on that path becomes an
// origin link (serial_chain.hpp) in millimetres: revolute and continuous joints rotate,
// prismatic joints translate (their values and limits in mm); fixed joints are folded
// into the next joint's origin, and those after the last moving joint into a fixed
// tool link. Limits come from <limit lower upper>; continuous joints get the range in
// UrdfOptions. Floating and planar joints on the path are errors.
#include <string>
#include <vector>

#include "alcal/kinematics/serial_chain.hpp"

namespace alcal {

struct UrdfOptions {
  std::string base_link;  // empty: the file's root link
  std::string tip_link;   // empty: the only leaf below the base (an error when there are several)
  double continuous_min = -3.14159265358979323846;  // range given to continuous joints [rad]
  double continuous_max = 3.14159265358979323846;
};

struct UrdfRobot {
  SerialChain chain;
  std::string source;  // the file name errors name
  std::string xml;     // the file's text, for writing the calibrated robot back
  std::string base_link, tip_link;
  // Per chain link, the URDF joints folded into it in base-to-tip order: fixed joints,
  // then the moving joint (for the tool link: fixed joints only).
  std::vector<std::vector<std::string>> joints;
  // Per chain link, the origins of those joints as read [mm].
  std::vector<std::vector<Pose>> joint_origins;
};

// Throws ConfigError naming the file, the line, the element and the joint or link for:
// malformed XML, a file urdfdom rejects, a missing base or tip link, a tip not below the
// base, a loop, a floating or planar joint on the path, a missing or inverted limit, a
// non-finite number, a zero axis.
UrdfRobot parse_urdf(const std::string& xml, const std::string& source, const UrdfOptions& options);
UrdfRobot load_urdf(const std::string& path, const UrdfOptions& options);

// The file's text with the joint origins on the path rewritten so that its chain has the
// kinematics of `calibrated` (a chain with robot.chain's links, e.g. identified from it):
// each moving joint's origin takes the new origin and the joint offset, the last fixed
// joint of the tool the new tool frame. Everything else (inertias, meshes, other links
// and joints) is kept. Numbers in %.17g, so the file reads back to the same chain.
std::string urdf_with_chain(const UrdfRobot& robot, const SerialChain& calibrated);

// A URDF rotation: R = Rz(yaw)·Ry(pitch)·Rx(roll); and back (roll, pitch, yaw).
Eigen::Matrix3d rotation_from_rpy(const Eigen::Vector3d& rpy);
Eigen::Vector3d rpy_from_rotation(const Eigen::Matrix3d& R);

}  // namespace alcal
