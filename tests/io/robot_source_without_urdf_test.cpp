// alcal_io built without urdfdom (ALCAL_URDF=OFF: the ARM cross builds): a URDF robot is
// an error that names the file, and TOML robots still load. With urdfdom,
// tests/io/urdf_*_test.cpp check the URDF reader itself.
#include <doctest/doctest.h>

#include "alcal/core/error.hpp"
#include "alcal/io/robot_source.hpp"
#include "test_support.hpp"

#ifndef ALCAL_HAVE_URDF
TEST_CASE("without urdfdom a URDF robot is an error naming the file, and TOML robots load") {
  const std::string urdf = alcal::test::data_path("icub_right_arm.urdf");
  const std::string message = urdf + ": this build of alcal reads no URDF robots";
  CHECK_THROWS_WITH_AS(alcal::load_robot_source(urdf), doctest::Contains(message.c_str()),
                       alcal::ConfigError);
  CHECK(alcal::load_robot_source(alcal::test::data_path("icub_right_arm.toml")).chain.dof() == 7);
}
#endif
