// Writes orocos-kdl's poses of 200 random configurations of a robot as a labeled CSV:
// the stored FK reference of the builds without KDL (tools/make-fk-reference).
//   alcal-kdl-reference ROBOT.toml OUT.csv
#include <cstdio>
#include <exception>

#include "alcal/io/csv.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "kinematics/kdl_reference.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: alcal-kdl-reference ROBOT.toml OUT.csv\n");
    return 2;
  }
  try {
    const alcal::DhChain robot = alcal::load_robot(argv[1]);
    alcal::Rng rng(2026);
    alcal::Dataset d{alcal::sample_configurations(robot, 200, rng), {}};
    if (!alcal::test::kdl_poses(robot, d.Q, d.Y)) {
      std::fprintf(stderr, "alcal-kdl-reference: KDL's solver failed\n");
      return 1;
    }
    alcal::write_dataset(argv[2], d);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "alcal-kdl-reference: %s\n", e.what());
    return 1;
  }
  return 0;
}
