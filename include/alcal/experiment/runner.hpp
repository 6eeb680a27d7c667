#pragma once
// Running an experiment grid (io/experiment.hpp) into a directory, and merging its
// finished cells: what `alcal experiment` and `alcal merge` do, for any program.
//
// The directory holds grid.toml (a copy of the grid; another grid's directory is
// refused), cells/<id>.csv and <id>.timing.csv (sealed cell files: a checksum and the
// grid's identity, io/cell_file.hpp) and claims/<id>.claim (io/cell_claim.hpp). A cell
// is finished when its results and timing files open; damaged or foreign cells are
// computed again; a cell another live runner claims is skipped. So runs can be sharded, killed and
// resumed, and two runners on one directory never compute a cell twice at once.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "alcal/calib/calibration.hpp"
#include "alcal/io/cell_claim.hpp"
#include "alcal/io/experiment.hpp"

namespace alcal {

// The calibration settings of one cell; `noise`: the cell's scenario's, or the grid's.
CalibrationConfig cell_config(const ExperimentGrid& g, const Cell& c,
                              const MeasurementNoise& noise);

struct ExperimentShard {
  int index = 1,
      count = 1;  // cells index-1, index-1+count, ... of grid_cells (1 <= index <= count)
};

struct RunnerOptions {
  ExperimentShard shard;
  int threads = 0;  // > 0: overrides the grid's threads per cell
  double claim_timeout =
      120;  // [s] after which another host's claim without a heartbeat is taken over
};

// What happened to one cell of the shard (position: 1-based within the shard).
struct CellEvent {
  enum class Kind { Computed, ClaimedElsewhere, Damaged };
  Kind kind = Kind::Computed;
  int position = 0, shard_cells = 0;
  std::string cell_id;
  double seconds = 0, final_position_mm = 0;  // Computed
  ClaimHolder holder;                         // ClaimedElsewhere
  std::string problem;  // Damaged: why its file was refused (it is computed again)
};
using CellCallback = std::function<void(const CellEvent&)>;

struct ShardReport {
  int cells = 0;                     // of this shard
  int computed = 0;                  // now
  int elsewhere = 0;                 // being computed by other runners
  std::vector<std::string> skipped;  // the grid's (method, model kind) pairs not run, why
  int finished_before() const { return cells - computed - elsewhere; }
};

// Runs the unfinished cells of `options.shard` of the grid file into `out_dir`. Every
// cell's settings are validated before any work. Throws ConfigError / FileError naming
// the file (grid, directory) and what is wrong.
ShardReport run_experiment(const std::string& grid_path, const std::string& out_dir,
                           const RunnerOptions& options, const CellCallback& on_cell = {});

struct MergeOptions {
  bool partial = false;  // merge the finished cells even when others are missing or damaged
};

struct MergeReport {
  std::size_t merged = 0, total = 0;
  std::vector<std::string> missing;  // results files of cells not finished yet (paths)
  std::vector<std::string> refused;  // damaged or foreign results files, why (not merged)
  std::vector<std::string> untimed;  // missing or damaged timing files of finished cells, why
  bool written = false;              // the tables were written
  bool complete() const { return missing.empty() && refused.empty() && untimed.empty(); }
};

// Writes results.csv, timing.csv, summary.csv and summary.md (which states the number of
// cells merged and expected) of the finished cells into `dir`. A study with a cell missing or
// damaged (its results or its timing file) is merged only with `options.partial`; otherwise
// nothing is written and the report names each such cell (written = false). Throws FileError
// when no cell is finished.
MergeReport merge_experiment(const std::string& dir, const MergeOptions& options = {});

}  // namespace alcal
