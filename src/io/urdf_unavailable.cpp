// alcal_io built without urdfdom (ALCAL_URDF=OFF, e.g. the ARM cross builds of
// tools/cross-test, which have no urdfdom for the target): URDF robots are an error that
// names the file; TOML robots work as everywhere.
#include "alcal/core/error.hpp"
#include "alcal/io/urdf_robot.hpp"

namespace alcal {
namespace {
[[noreturn]] void no_urdf(const std::string& source) {
  throw ConfigError(source +
                    ": this build of alcal reads no URDF robots (built without urdfdom, "
                    "ALCAL_URDF=OFF); use a TOML robot file");
}
}  // namespace

UrdfRobot parse_urdf(const std::string&, const std::string& source, const UrdfOptions&) {
  no_urdf(source);
}
UrdfRobot load_urdf(const std::string& path, const UrdfOptions&) { no_urdf(path); }
std::string urdf_with_chain(const UrdfRobot& robot, const SerialChain&) { no_urdf(robot.source); }

}  // namespace alcal
