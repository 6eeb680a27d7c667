#include "alcal/io/robot_source.hpp"

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/robot_file.hpp"

namespace alcal {

bool is_urdf_file(const std::string& path) {
  return path.size() >= 5 && path.compare(path.size() - 5, 5, ".urdf") == 0;
}

RobotSource load_robot_source(const std::string& path, const UrdfOptions& links) {
  const bool urdf = is_urdf_file(path);
  if (!urdf && (!links.base_link.empty() || !links.tip_link.empty()))
    throw ConfigError("base_link and tip_link choose the chain of a URDF robot (a .urdf file); " +
                      (path.empty() ? std::string("no robot file was given (the embedded iCub arm)")
                                    : path + " is not one"));
  if (path.empty()) return {default_robot(), std::nullopt};
  if (!urdf) return {load_robot(path), std::nullopt};
  // read_file: a file that cannot be read is a FileError, as for a TOML robot.
  UrdfRobot r = parse_urdf(read_file(path), path, links);
  for (std::size_t k = 0; k < r.joints.size(); ++k)
    if (r.chain.links()[k].prismatic)
      throw ConfigError(path + ": joint '" + r.joints[k].back() +
                        "' is prismatic; configurations are joint angles in degrees (CSV "
                        "columns, arrays), so only revolute and continuous joints are handled");
  DhChain chain = r.chain;
  return {std::move(chain), std::move(r)};
}

std::string robot_source_text(const RobotSource& from, const DhChain& chain,
                              const std::string& out_path) {
  if (!is_urdf_file(out_path)) try {
      return robot_to_toml(chain);
    } catch (const ConfigError& e) {
      throw ConfigError(out_path + ": " + e.what());
    }
  if (!from.urdf)
    throw ConfigError(
        out_path + ": a URDF file is written into the URDF file the robot came from; this robot " +
        "is a DH table (TOML)");
  return urdf_with_chain(*from.urdf, chain);
}

std::vector<std::string> link_names(const RobotSource& robot) {
  std::vector<std::string> names;
  for (int i = 0; i < robot.chain.num_links(); ++i) {
    std::string name = "link" + std::to_string(i);
    if (robot.urdf && std::size_t(i) < robot.urdf->joints.size() &&
        !robot.urdf->joints[std::size_t(i)].empty())
      name = robot.chain.links()[std::size_t(i)].fixed ? "tool"
                                                       : robot.urdf->joints[std::size_t(i)].back();
    names.push_back(name);
  }
  return names;
}

std::vector<std::string> joint_names(const RobotSource& robot) {
  std::vector<std::string> joints;
  if (!robot.urdf) return joints;
  const auto names = link_names(robot);
  for (int j = 0; j < robot.chain.dof(); ++j)
    joints.push_back(names[std::size_t(robot.chain.active_link(j))]);
  return joints;
}

}  // namespace alcal
