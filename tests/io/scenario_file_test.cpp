#include "alcal/io/scenario_file.hpp"

#include <doctest/doctest.h>

#include "alcal/core/error.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "test_support.hpp"

using namespace alcal;

namespace {
std::string scenario_error(const std::string& text) {
  try {
    parse_scenario(text, "s.toml", ALCAL_DATA_DIR);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST_CASE("the shipped scenarios load and name their robot in one place") {
  const Scenario g = load_scenario(test::data_path("scenarios/geometric.toml"));
  CHECK(g.name == "geometric");
  CHECK(g.perturbation.a_mm == 2.0);
  CHECK(!g.errors.any());
  CHECK(g.noise.position_mm == 0.1);
  const Scenario c = load_scenario(test::data_path("scenarios/compliant.toml"));
  CHECK(c.errors.compliance_deg_per_nm == 0.1);
  CHECK(c.errors.link_mass_kg.size() == 10);
  CHECK(c.errors.gravity == Eigen::Vector3d(-9.81, 0, 0));
  // Same seed and perturbation: the compliant robot is the geometric one plus its errors.
  Rng rng(1);
  const Eigen::MatrixXd Q = sample_configurations(g.nominal, 20, rng);
  CHECK(g.true_robot().chain().forward_batch(Q) == c.true_robot().chain().forward_batch(Q));
  CHECK(g.true_robot().poses(Q) != c.true_robot().poses(Q));
  // The backlash scenario is the compliant robot plus backlash: its poses differ by the
  // dead band and depend on the direction each joint came from.
  const Scenario b = load_scenario(test::data_path("scenarios/backlash.toml"));
  CHECK(b.errors.backlash_deg == 0.05);
  Eigen::MatrixXd up(Q.rows(), 3);
  const Eigen::VectorXd lo = c.nominal.lower(), hi = c.nominal.upper();
  for (int i = 0; i < 3; ++i) up.col(i) = lo + (hi - lo) * (0.6 + 0.1 * i);
  const Eigen::MatrixXd pc = c.true_robot().poses(up), pb = b.true_robot().poses(up);
  CHECK((pc - pb).topRows(3).cwiseAbs().maxCoeff() > 1e-6);
  Eigen::MatrixXd down = up.rowwise().reverse();
  CHECK((b.true_robot().poses(down).col(2) - pb.col(0)).norm() >
        1e-6);  // the same command, reached downwards
}

TEST_CASE("a scenario's robot path is relative to the scenario file") {
  const Scenario s =
      parse_scenario("robot = \"icub_right_arm_root.toml\"\n", "s.toml", ALCAL_DATA_DIR);
  CHECK(s.nominal.name() == "icub_right_arm_root");
  CHECK(s.name == "s");
  CHECK(scenario_error("robot = \"missing.toml\"\n").rfind("s.toml:1: field 'robot': ", 0) == 0);
}

TEST_CASE("scenario file errors name the file, line and field") {
  CHECK(scenario_error("seeds = 3\n") == "s.toml:1: unknown field 'seeds'");
  CHECK(scenario_error("[perturbation]\na_mm = -1\n") ==
        "s.toml:2: field 'a_mm' must be finite and >= 0");
  CHECK(scenario_error("[errors]\ncompliance = 1\n") ==
        "s.toml:2: [errors]: unknown field 'compliance'");
  CHECK(scenario_error("[errors]\nlink_mass_kg = [1, 2]\n") ==
        "s.toml:2: field 'link_mass_kg' has 2 values; the robot has 10 links");
  CHECK(scenario_error("[errors]\ngravity = [0, 0]\n") ==
        "s.toml:2: field 'gravity' must be an array of 3 numbers [m/s^2]");
  CHECK(scenario_error("[errors]\nencoder_harmonics = 0\n") ==
        "s.toml:2: field 'encoder_harmonics' = 0; must be >= 1");
  CHECK(scenario_error("noise = 3\n") == "s.toml:1: 'noise' must be a table");
  CHECK(scenario_error("[noise]\nposition_mm = \"x\"\n") ==
        "s.toml:2: field 'position_mm' must be a number");
  CHECK(scenario_error("seed = ").rfind("s.toml:1:", 0) == 0);
  // An integer with no exact double (fuzzer find) is still a number.
  CHECK(scenario_error("[errors]\ncompliance_deg_per_nm = 2222222222222222222\n") == "no error");
  CHECK_THROWS_WITH_AS(
      parse_scenario("[errors]\ncompliance_deg_per_nm = 2222222222222222222\n", "s.toml", ".")
          .true_robot(),
      doctest::Contains("compliance_deg_per_nm = 2222222222222222336.000000; must be <= 10"),
      ConfigError);
}
