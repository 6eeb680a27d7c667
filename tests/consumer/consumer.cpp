// Uses an installed alcal: reads configurations (degrees, CSV) for the embedded iCub
// arm and prints them with their poses, as `alcal fk` does; the test compares the two outputs.
#include <cstdio>
#include <exception>

#include "alcal/calib/metrics.hpp"
#include "alcal/io/csv.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/pose.hpp"
#include "alcal/version.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer configs.csv (alcal %s)\n", ALCAL_VERSION);
    return 2;
  }
  try {
    const alcal::DhChain robot = alcal::default_robot();
    alcal::Dataset data = alcal::read_dataset(argv[1], robot);
    data.Y = robot.forward_batch(data.Q);
    std::fputs(alcal::format_dataset(data).c_str(), stdout);
    // A pose compared with itself has no error: the calib target links and runs.
    const alcal::PoseErrors self = alcal::pose_errors(data.Y, data.Y);
    // A fixed-size vectorizable type across the boundary (its alignment depends on the
    // consumer's flags unless the package fixes it): the quaternion of a rotation and back.
    const Eigen::Vector4d q = data.Y.col(0).tail<4>();
    const Eigen::Vector4d back =
        alcal::quaternion_from_rotation(alcal::rotation_from_quaternion(q));
    const bool round_trip = (back - q).norm() < 1e-12 || (back + q).norm() < 1e-12;
    return self.position_mm == 0 && round_trip ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
