// The settings table (io/settings_table.hpp) from both of its ends: the options of
// `alcal calibrate` (src/cli/setting_options.cpp and the binary's --help) and the base
// settings of a grid file (parse_grid).
#include "alcal/io/settings_table.hpp"

#include <doctest/doctest.h>

#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "alcal/core/error.hpp"
#include "alcal/experiment/runner.hpp"
#include "alcal/io/experiment.hpp"
#include "setting_options.hpp"
#include "test_support.hpp"

using alcal::test::run_cli;

namespace {

const std::string kAxes =
    "methods = [\"gsx\"]\nmodes = [\"pool\"]\npools = [1000]\n[[batch]]\nsize = 10\n"
    "iterations = 2\n";

// A value for each row that is not its default and passes its checks, as the command
// line writes it and as a grid file writes it.
struct Given {
  std::string flag_value, toml_value;
};
Given non_default(const alcal::SettingRow& row) {
  const std::string key = row.key;
  if (key == "preset") return {"thesis", "\"thesis\""};
  if (key == "features") return {"jacobian", "\"jacobian\""};
  if (key == "hybrid_base") return {"nominal", "\"nominal\""};
  if (key == "compliance") return {"lumped", "\"lumped\""};
  if (key == "optimizer") return {"direct-l", "\"direct-l\""};
  if (key == "pose_counts") return {"5,9", "[5, 9]"};
  if (key == "payload_com_mm") return {"0,0,50", "\"0,0,50\""};
  if (key == "gear_ratios") return {"100,0,50", "\"100,0,50\""};
  return std::visit(
      [](const auto& a) -> Given {
        using T = std::decay_t<decltype(a.get(alcal::RunSettings{}))>;
        if constexpr (std::is_same_v<T, bool>) return {"", "true"};
        if constexpr (std::is_same_v<T, double>) return {"0.25", "0.25"};
        return {"3", "3"};
      },
      row.access);
}

alcal::RunSettings from_flags(const std::vector<std::string>& args) {
  CLI::App app;
  alcal::cli::SettingOptions options(&app);
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  app.parse(reversed);
  return options.settings();
}

// pose_counts replaces the [[batch]] tables.
alcal::ExperimentGrid from_grid(const std::string& settings) {
  const std::string axes = settings.find("pose_counts") == std::string::npos
                               ? kAxes
                               : kAxes.substr(0, kAxes.find("[[batch]]"));
  return alcal::parse_grid(settings + axes, "g.toml");
}

// Every row's value through its own getter, as text: two settings are the same when these
// are.
std::vector<std::string> values(const alcal::RunSettings& s) {
  std::vector<std::string> out;
  for (const auto& row : alcal::settings_table())
    std::visit(
        [&](const auto& a) {
          using T = std::decay_t<decltype(a.get(s))>;
          const T v = a.get(s);
          if constexpr (std::is_same_v<T, std::string>)
            out.push_back(v);
          else if constexpr (std::is_same_v<T, std::vector<long>>) {
            std::string t;
            for (long x : v) t += std::to_string(x) + ",";
            out.push_back(t);
          } else
            out.push_back(std::to_string(v));
        },
        row.access);
  return out;
}

std::string grid_error(const std::string& grid) {
  try {
    from_grid(grid);
  } catch (const alcal::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("a flag and its grid key give the same settings, different from the defaults") {
  const alcal::RunSettings defaults;
  for (const auto& row : alcal::settings_table()) {
    if (!*row.flag || !*row.key) continue;
    const std::string flag = row.flag;
    CAPTURE(flag);
    const Given v = non_default(row);
    std::vector<std::string> args{row.flag};
    if (!v.flag_value.empty()) args.push_back(v.flag_value);
    std::string text = std::string(row.key) + " = " + v.toml_value + "\n";
    // The plateau rule's two settings go together.
    if (row.key == std::string("plateau_percent")) {
      args.insert(args.end(), {"--plateau-batches", "2"});
      text += "plateau_batches = 2\n";
    }
    if (row.key == std::string("plateau_batches")) {
      args.insert(args.end(), {"--plateau", "2"});
      text += "plateau_percent = 2\n";
    }
    const alcal::RunSettings by_flag = from_flags(args);
    const alcal::RunSettings by_key = from_grid(text).base;
    CHECK(values(by_flag) == values(by_key));
    CHECK(values(by_flag) != values(defaults));
  }
  // A few members by hand, not through the table's getters.
  const auto s = from_flags({"--reps", "4", "--plateau", "2.5", "--mode", "query", "--normalize",
                             "--pose-counts", "5,9", "--train-steps", "7"});
  CHECK(s.config.schedule.repetitions == 4);
  CHECK(s.config.stopping.plateau_percent == 2.5);
  CHECK(s.config.selection.mode == alcal::SelectionMode::Query);
  CHECK(s.config.selection.normalize_inputs);
  CHECK(s.config.schedule.pose_counts == std::vector<Eigen::Index>{5, 9});
  CHECK(s.overrides.train_steps == 7);
  const auto g = from_grid(
      "repetitions = 4\nplateau_percent = 2.5\nplateau_batches = 1\n"
      "query_evaluations = 99\ntest_size = 7\n");
  CHECK(g.base.config.schedule.repetitions == 4);
  CHECK(g.base.config.stopping.plateau_percent == 2.5);
  CHECK(g.base.config.selection.query.evaluations == 99);
  CHECK(g.base.config.schedule.test_size == 7);
}

TEST_CASE("the default preset is one: CalibrationConfig's, the command line's and a grid's") {
  CHECK(alcal::CalibrationConfig{}.preset.name == alcal::kDefaultPreset);
  CHECK(from_flags({}).preset == alcal::kDefaultPreset);
  CHECK(from_grid("").base.preset == alcal::kDefaultPreset);
  CHECK(std::string(alcal::kDefaultPreset) == "default");
}

TEST_CASE("every row with a flag is in alcal calibrate --help, every row with a key in grids") {
  const auto help = run_cli("calibrate --help");
  REQUIRE(help.status == 0);
  int flags = 0, keys = 0;
  for (const auto& row : alcal::settings_table()) {
    const std::string flag = row.flag, key = row.key;
    CAPTURE(flag);
    CAPTURE(key);
    if (*row.flag) {
      ++flags;
      CHECK(help.output.find(std::string("  ") + row.flag + " ") != std::string::npos);
      CHECK(help.output.find(row.help) != std::string::npos);
    }
    if (*row.key) {
      ++keys;
      const std::string partner =
          row.key == std::string("plateau_percent")   ? "plateau_batches = 2\n"
          : row.key == std::string("plateau_batches") ? "plateau_percent = 2\n"
                                                      : "";
      CHECK_NOTHROW(
          from_grid(std::string(row.key) + " = " + non_default(row).toml_value + "\n" + partner));
    }
    CHECK((*row.flag || *row.key));
  }
  CHECK(flags >= 30);
  CHECK(keys >= 25);
  CHECK(grid_error("colour = 3\n").find("unknown field 'colour'") != std::string::npos);
}

TEST_CASE("errors name the flag on the command line and the key with its line in a grid") {
  // A grid: an unknown key, a value of the wrong type, out of bounds, an unknown name.
  CHECK(grid_error("name = \"x\"\n\ncolour = 3\n").find("g.toml:3: unknown field 'colour'") !=
        std::string::npos);
  CHECK(grid_error("seed = 1\nrepetitions = 0\n")
            .find("g.toml:2: field 'repetitions' = 0; must be >= 1") != std::string::npos);
  CHECK(grid_error("ridge = 0\n").find("g.toml:1: field 'ridge' must be > 0") != std::string::npos);
  CHECK(grid_error("normalize = 1\n").find("g.toml:1: field 'normalize' must be true or false") !=
        std::string::npos);
  CHECK(grid_error("\nhybrid_base = \"truth\"\n")
            .find("g.toml:2: field 'hybrid_base': unknown value 'truth'") != std::string::npos);
  // A cell's settings the library rejects, named by the key that set the field.
  const alcal::ExperimentGrid g = alcal::parse_grid(
      "methods = [\"random\"]\nmodes = [\"pool\"]\npools = [100]\nmodel_kinds = [\"dh\"]\n"
      "\nuncertainty_below = 0.5\n[[batch]]\nsize = 10\niterations = 2\n",
      "g.toml");
  const auto cells = alcal::grid_cells(g);
  REQUIRE(cells.size() == 1);
  std::string message;
  try {
    validate(alcal::cell_config(g, cells[0], {}));
  } catch (const alcal::ConfigError& e) {
    message = alcal::grid_setting_error(g, e).what();
  }
  CHECK(message.find("g.toml:6: field 'uncertainty_below' = 0.5") != std::string::npos);
  CHECK(message.find("model kind dh has no MC-dropout uncertainty") != std::string::npos);

  // The command line: a bad name, a value out of bounds, a field the library rejects.
  auto fails = [](const std::vector<std::string>& args, const std::string& text) {
    CAPTURE(text);
    std::string message;
    try {
      const auto s = alcal::calibration_config(from_flags(args));
      alcal::cli::validate_naming_flags(s);
    } catch (const alcal::ConfigError& e) {
      message = e.what();
    }
    CHECK(message.find(text) != std::string::npos);
  };
  fails({"--mode", "sideways"}, "--mode: unknown value 'sideways' (valid: pool, query)");
  fails({"--method", "best"}, "--method: unknown method 'best'");
  fails({"--reps", "0"}, "--reps = 0; must be >= 1");
  fails({"--model-kind", "dh", "--uncertainty-below", "0.5"},
        "--uncertainty-below = 0.500000; model kind dh has no MC-dropout uncertainty");
  fails({"--model-kind", "dh", "--method", "bait", "--ridge", "-1"},
        "--ridge = -1.000000; must be > 0");
  const auto r = run_cli("calibrate --threads 0 --out /nonexistent/r.csv");
  CHECK(r.status != 0);
  CHECK(r.output.find("--threads") != std::string::npos);
}
