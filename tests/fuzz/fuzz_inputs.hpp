#pragma once
// What each fuzz target does with one input: parse it and either get a valid value or
// a clean error of the documented type. Shared by the libFuzzer targets and by the
// replay test of the normal suite (corpus and regression inputs).
#include <algorithm>
#include <string>
#include <string_view>
#include <vector>

#include "alcal/core/error.hpp"
#include "alcal/io/cell_file.hpp"
#include "alcal/io/csv.hpp"
#include "alcal/io/experiment.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/io/scenario_file.hpp"
#include "alcal/model/model.hpp"

namespace alcal::fuzz {

// Returns true when the input parsed, false for a clean error; anything else escapes.
inline bool csv_input(const std::string& text) {
  static const DhChain robot = default_robot();
  bool any = false;
  for (bool labels : {false, true})
    for (bool clamp : {false, true}) {
      try {
        const Dataset d = parse_dataset(text, "fuzz.csv", robot, {labels, clamp});
        if (d.Q.rows() != robot.dof() || (labels && !d.labeled()) || !d.Q.allFinite())
          __builtin_trap();
        any = true;
      } catch (const FileError&) {
      }
    }
  return any;
}

inline bool robot_input(const std::string& text) {
  try {
    const DhChain c = parse_robot(text, "fuzz.toml");
    std::vector<double> q(std::size_t(c.dof()), 0.0);
    (void)c.forward(q.data());
    (void)parse_robot(robot_to_toml(c), "roundtrip.toml");  // what we write we read
    return true;
  } catch (const ConfigError&) {
    return false;
  }
}

inline bool grid_input(const std::string& text) {
  try {
    const ExperimentGrid g = parse_grid(text, "fuzz.toml");
    // Bound the enumeration: a grid may legitimately name very many cells.
    if (double(g.methods.size()) * double(g.modes.size()) * double(g.batches.size()) *
            double(g.base.config.schedule.repetitions) *
            double(std::max<std::size_t>(1, g.pools.size())) *
            double(std::max<std::size_t>(1, g.scenarios.size())) * double(g.model_kinds.size()) <
        1e5)
      (void)grid_cells(g);
    return true;
  } catch (const ConfigError&) {
    return false;
  }
}

inline bool scenario_input(const std::string& text) {
  try {
    const Scenario s = parse_scenario(text, "fuzz.toml", ".");
    const TrueRobot truth = s.true_robot();
    const Eigen::VectorXd q = (s.nominal.lower() + s.nominal.upper()) / 2;
    ArmState state = truth.start_state();
    (void)truth.move_to(q.data(), state);
    return true;
  } catch (const ConfigError&) {
    return false;
  }
}

inline bool model_input(const std::string& bytes) {
  try {
    const Model m = deserialize_model(bytes, "fuzz.alm");
    const Eigen::MatrixXd q = Eigen::MatrixXd::Zero(m.input.size(), 1);
    (void)m.predict_poses(q);
    return true;
  } catch (const FileError&) {
    return false;
  }
}

// A cell file of the stamp below: sealed, and its table a results table.
inline bool cell_input(const std::string& bytes) {
  try {
    const std::string table =
        open_cell_file(bytes, {"00000000000000aa", "gsx_pool_b20_p300_r0", "fuzz"}, "fuzz.csv");
    (void)parse_results(table, "fuzz.csv");
    return true;
  } catch (const FileError&) {
    return false;
  }
}

}  // namespace alcal::fuzz
