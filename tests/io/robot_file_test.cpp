#include "alcal/io/robot_file.hpp"

#include <doctest/doctest.h>

#include "alcal/core/error.hpp"
#include "alcal/kinematics/true_robot.hpp"

using namespace alcal;

namespace {
std::string robot_error(const std::string& text) {
  try {
    parse_robot(text, "r.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}
const std::string kLink = "[[link]]\na = 1\nd = 2\nalpha = 90\noffset = 0\n";
}  // namespace

TEST_CASE("robot file errors name the file, the link and the field") {
  CHECK(robot_error("name = \"x\"\n") ==
        "r.toml: no [[link]] tables (a robot needs at least one link)");
  CHECK(robot_error("[[link]]\na = 1\nalpha = 0\noffset = 0\nfixed = 0\n") ==
        "r.toml:1: link 0: missing field 'd'");
  CHECK(robot_error(kLink + "min = 10\nmax = \"20\"\n") ==
        "r.toml:7: link 0: field 'max' must be a number");
  CHECK(robot_error(kLink + "min = 10\nmax = 5\n") ==
        "r.toml:1: link 0: min (10.000000) > max (5.000000)");
  CHECK(robot_error(kLink + "min = 10\n") ==
        "r.toml:1: link 0: missing field 'max' (an active joint needs min and max; a fixed link "
        "needs 'fixed')");
  CHECK(robot_error(kLink + "fixed = 0\n") == "r.toml: no active joint (every link is 'fixed')");
  CHECK(robot_error(kLink + "min = 0\nmax = nan\n") ==
        "r.toml:7: link 0: field 'max' must be finite");
  CHECK(robot_error(kLink + "min = 0\nmax = 1\nlength = 3\n") ==
        "r.toml:8: link 0: unknown field 'length'");
  CHECK(
      robot_error("base = [[1,0,0,0],[0,2,0,0],[0,0,1,0],[0,0,0,1]]\n" + kLink +
                  "min = 0\nmax = 1\n") ==
      "r.toml:1: field 'base': must be a rigid transform (orthonormal rotation, last row 0 0 0 1)");
  CHECK(robot_error("a = = 1").starts_with("r.toml:1:"));
}

TEST_CASE("a perturbed robot written as TOML loads back to the same chain") {
  Rng rng(9);
  const DhChain p =
      perturb(default_robot(), {.a_mm = 1, .d_mm = 1, .alpha_deg = 1, .offset_deg = 1}, rng);
  const DhChain r = parse_robot(robot_to_toml(p), "p.toml");
  const double q[7] = {-0.5, 1.0, 0.3, 1.2, 0.1, -0.6, 0.2};
  CHECK((r.forward(q).t - p.forward(q).t).norm() < 1e-12);
  CHECK((r.forward(q).R - p.forward(q).R).norm() < 1e-14);
}
