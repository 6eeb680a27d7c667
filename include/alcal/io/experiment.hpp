#pragma once
// Experiment grids (TOML) of independent calibration cells, and the merge of finished
// cells into summary tables. A cell is one repetition of one (method, mode, batch,
// pool) combination; its results are a small CSV file written atomically, so a run can
// be sharded across processes or machines, killed and resumed.
//
//   name = "thesis"
//   preset = "thesis"                      # thesis | thesis-as-reported | default
//   methods = ["random", "gsx", "igs", "mcd"]
//   modes = ["pool", "query"]
//   pools = [10000, 20000]                 # pool mode only
//   repetitions = 5
//   seed = 1
//   query_evaluations = 2000               # or query_seconds = 1.0
//   [[batch]]                              # batch sizes with their iterations
//   size = 250
//   iterations = 5
//   # optional: robot, true_robot (paths relative to the grid file), and any base
//   # setting of the settings table (io/settings_table.hpp; docs/cli.md's calibrate
//   # options): preset, noise_pos, noise_rot, normalize, test_size, optimizer, threads,
//   # pretrain_samples, pretrain_epochs, train_epochs, replay_ratio, train_steps, route,
//   # max_poses, target_mm, plateau_percent, plateau_batches, uncertainty_below,
//   # diverse_m, uncertainty_weight, movement_penalty, hybrid_base, features, ridge,
//   # bait_targets, pose_counts (measured poses after each iteration, instead of the
//   # [[batch]] tables)
//   # Realistic studies (docs/studies/realistic-robot.md):
//   # scenarios = ["scenarios/compliant.toml"] (relative to the grid file; instead of
//   # robot, true_robot and noise), model_kinds = ["mlp", "hybrid", "dh"]
//   # Recorded logs replayed (calib/replay.hpp), beside or instead of scenarios:
//   # [[replay]]
//   # name = "motoman"                    # the cells' prefix (default: the log's stem)
//   # measurements = "logs/motoman.csv"   # paths relative to the grid file
//   # robot = "motoman.urdf"              # base_link, tip_link: a URDF's chain
//   # cell = "cell.toml"                  # optional; length_unit, test_fraction,
//   #                                     # reject_sigma as calibrate --replay's
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "alcal/calib/calibration.hpp"
#include "alcal/io/results_file.hpp"
#include "alcal/io/settings_table.hpp"

namespace alcal {

// A grid is base settings (the settings table's keys: io/settings_table.hpp) and axes;
// a cell is one value of each axis and one repetition.
struct ExperimentGrid {
  struct Batch {
    long size = 0;
    int iterations = 0;
  };
  std::string name = "experiment";
  std::string source;                    // the file it was read from
  RunSettings base;                      // every cell's settings before its axes
  std::map<std::string, int> key_lines;  // the line of each key the file gives
  std::string robot, true_robot;         // empty: the embedded iCub right arm
  // The axes. batches: one {0, n} when base.config.pose_counts holds the schedule.
  std::vector<Method> methods;
  std::vector<SelectionMode> modes;
  std::vector<long> pools;
  std::vector<Batch> batches;
  std::vector<std::string> scenarios;  // scenario file paths (resolved); empty: robot/true_robot
  // A recorded log the cells replay (paths resolved; loaded by the runner).
  struct Replay {
    std::string name, measurements, robot, base_link, tip_link, cell;
    std::string length_unit = "mm";
    double test_fraction = 0.5, reject_sigma = 4;
  };
  std::vector<Replay> replays;
  std::vector<ModelKind> model_kinds{ModelKind::Mlp};
};

// A library error about a cell's settings, naming the grid file, and the key and its line
// when a key of the file sets the field at fault.
ConfigError grid_setting_error(const ExperimentGrid& g, const ConfigError& e);

// Throws ConfigError naming the file, line and field: unknown keys, an unknown method,
// mode or preset, sizes < 1, zero iterations, a batch larger than a pool, ...
ExperimentGrid parse_grid(const std::string& toml_text, const std::string& source);
ExperimentGrid load_grid(const std::string& path);

struct Cell {
  Method method = Method::Random;
  SelectionMode mode = SelectionMode::Pool;
  long batch = 0, pool = 0;  // pool 0 in query mode; batch 0: the grid's pose_counts
  int iterations = 0, rep = 0;
  std::string scenario,
      scenario_name;  // path and file stem, or empty and the replay's name; both empty: the
                      // grid's robot and true robot
  ModelKind model = ModelKind::Mlp;
  int replay = -1;  // index into the grid's replays, or -1
  // File stem, e.g. "gsx_pool_b250_p20000_r3" or "compliant_hybrid_gsx_pool_b0_p20000_r3".
  std::string id() const;
  CellKey key() const {
    return {to_string(method),
            to_string(mode),
            batch,
            pool,
            scenario_name.empty() ? "none" : scenario_name,
            to_string(model)};
  }
};
// Every cell of the grid in a fixed order (scenario then replay, model, mode, batch, pool,
// method, rep);
// model kind dh runs only with the methods that need no network (random, gsx and the
// design selectors); a design selector only where the model has the features it asks for
// (with auto features, maxdet and bait skip model kind mlp).
std::vector<Cell> grid_cells(const ExperimentGrid& g);
// The (method, model kind) pairs of the grid that grid_cells leaves out, each with why
// ("maxdet with model kind mlp: ..."): the runner reports them and summary.md lists them.
std::vector<std::string> grid_skips(const ExperimentGrid& g);

// One parsed row of a results table.
struct ResultRow {
  CellKey key;
  IterationRecord record;
};
std::vector<ResultRow> parse_results(const std::string& csv_text, const std::string& source);

// summary.csv: mean and SEM per (method, mode, batch, pool, iteration) and the ratio
// e_R / e_AL (thesis Eq. 5.1) against Random of the same mode, batch, pool and
// iteration where Random ran. summary.md: the same as markdown tables, below a line with
// the number of cells merged of the grid's cells (fewer: a partial study) and the
// (method, model kind) pairs the grid skipped (grid_skips).
std::string summary_csv(const std::vector<ResultRow>& rows);
std::string summary_markdown(const std::vector<ResultRow>& rows, const std::string& title,
                             std::size_t cells_merged, std::size_t cells_expected,
                             const std::vector<std::string>& skipped = {});

}  // namespace alcal
