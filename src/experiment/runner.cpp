#include "alcal/experiment/runner.hpp"

#include <chrono>
#include <filesystem>
#include <map>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/experiment/optimizer.hpp"
#include "alcal/io/cell_file.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/io/scenario_file.hpp"
#include "alcal/select/method_registry.hpp"

namespace fs = std::filesystem;

namespace alcal {

CalibrationConfig cell_config(const ExperimentGrid& g, const Cell& c,
                              const MeasurementNoise& noise) {
  CalibrationConfig cfg = calibration_config(g.base);
  SelectionSettings& sel = cfg.selection;
  sel.query.minimizer = minimizer_by_name(g.base.optimizer, sel.query.direct_mode);
  // The cell's axes.
  sel.method = c.method;
  sel.mode = c.mode;
  if (sel.mode == SelectionMode::Pool) sel.pool_size = c.pool;
  if (!is_design_method(sel.method)) sel.design = DesignSettings{};  // the others take none
  if (method_info(sel.method).own_features) sel.design.features = FeatureMap::Auto;
  cfg.model.kind = c.model;
  ScheduleSettings& sch = cfg.schedule;
  sch.batch = c.batch;
  sch.iterations = c.iterations;
  if (c.batch != 0) sch.pose_counts.clear();  // batch 0: the base's pose_counts schedule
  sch.repetitions = 1;
  sch.seed = g.base.config.schedule.seed + std::uint64_t(c.rep);  // as repetition c.rep of one run
  cfg.noise = noise;
  return cfg;
}

namespace {

std::string cell_results(const std::string& dir, const Cell& c) {
  return (fs::path(dir) / "cells" / (c.id() + ".csv")).string();
}
std::string cell_timing(const std::string& dir, const Cell& c) {
  return (fs::path(dir) / "cells" / (c.id() + ".timing.csv")).string();
}

// The table of a finished cell's results file, or why it is not one (missing: empty
// reason and no table).
struct CellState {
  bool finished = false;
  std::string table, problem;
};
CellState read_cell(const std::string& path, const CellStamp& stamp) {
  CellState s;
  if (!fs::exists(path)) return s;
  try {
    s.table = open_cell_file(read_file(path), stamp, path);
    s.finished = true;
  } catch (const FileError& e) {
    s.problem = e.what();
  }
  return s;
}

CellStamp results_stamp(const std::string& grid_id, const Cell& c) { return {grid_id, c.id()}; }
CellStamp timing_stamp(const std::string& grid_id, const Cell& c) {
  return {grid_id, c.id() + ".timing"};
}

// A cell is finished when both its files open: results (the mark of a finished cell,
// written last) and timing. A missing timing file beside a finished results file is a
// damaged cell too.
struct FinishedCell {
  CellState results, timing;
  bool finished() const { return results.finished && timing.finished; }
  // Why the cell is not finished; empty when it is, or when it was never written.
  std::string problem(const std::string& timing_path) const {
    if (!results.problem.empty()) return results.problem;
    if (!results.finished) return "";
    if (!timing.problem.empty()) return timing.problem;
    if (!timing.finished) return timing_path + ": missing (the results file is there)";
    return "";
  }
};
FinishedCell read_finished_cell(const std::string& dir, const std::string& grid_id, const Cell& c) {
  return {read_cell(cell_results(dir, c), results_stamp(grid_id, c)),
          read_cell(cell_timing(dir, c), timing_stamp(grid_id, c))};
}

void remove_abandoned_temporaries(const fs::path& dir, double stale_after) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos &&
        is_abandoned_temporary(e.path().string(), stale_after))
      fs::remove(e.path());
}

}  // namespace

ShardReport run_experiment(const std::string& grid_path, const std::string& out_dir,
                           const RunnerOptions& options, const CellCallback& on_cell) {
  ExperimentGrid grid = load_grid(grid_path);
  if (options.threads > 0) grid.base.config.threads = options.threads;
  const DhChain grid_nominal = grid.robot.empty() ? default_robot() : load_robot(grid.robot);
  const TrueRobot grid_truth = grid.true_robot.empty() ? grid_nominal : load_robot(grid.true_robot);
  const auto cells = grid_cells(grid);
  std::map<std::string, Scenario> scenarios;  // each file read once
  for (const auto& path : grid.scenarios) {
    Scenario scenario = load_scenario(path);
    // A cell's loop is on target rows, not poses: the grid's cells and summaries are not it.
    if (scenario.cell)
      throw ConfigError(grid_path + ": scenario " + path +
                        " measures through a cell (target rows), which grids do not run yet: "
                        "run it with calibrate --scenario, or compare selectors on it with "
                        "tools/study-replay --scenario");
    scenarios.emplace(path, std::move(scenario));
  }
  auto config = [&](const Cell& cell) {
    return cell_config(
        grid, cell,
        cell.scenario.empty() ? grid.base.config.noise : scenarios.at(cell.scenario).noise);
  };
  for (const auto& cell : cells) try {  // fail before any work
      validate(config(cell));
    } catch (const ConfigError& e) {
      throw grid_setting_error(grid, e);
    }
  const fs::path dir(out_dir), cells_dir = dir / "cells", claims_dir = dir / "claims";
  fs::create_directories(cells_dir);
  fs::create_directories(claims_dir);
  const std::string text = read_file(grid_path), copy = (dir / "grid.toml").string();
  if (fs::exists(copy) && read_file(copy) != text)
    throw ConfigError(out_dir + " holds the results of another grid (" + copy + " differs from " +
                      grid_path + ")");
  if (!fs::exists(copy)) write_file_atomically(copy, text);
  const std::string grid_id = grid_identity(text);
  // Temporary files of killed runners never carry a final name: remove them (not
  // those a live runner is writing).
  remove_abandoned_temporaries(dir, options.claim_timeout);
  remove_abandoned_temporaries(cells_dir, options.claim_timeout);
  ShardReport report;
  report.skipped = grid_skips(grid);
  int done = 0;
  for (std::size_t i = 0; i < cells.size(); ++i)
    report.cells += int(i % std::size_t(options.shard.count)) == options.shard.index - 1;
  auto event = [&](CellEvent::Kind kind, const Cell& cell) {
    CellEvent e;
    e.kind = kind;
    e.position = done;
    e.shard_cells = report.cells;
    e.cell_id = cell.id();
    return e;
  };
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (int(i % std::size_t(options.shard.count)) != options.shard.index - 1) continue;
    const Cell& cell = cells[i];
    ++done;
    const std::string results_path = cell_results(out_dir, cell),
                      claim_path = (claims_dir / (cell.id() + ".claim")).string();
    const FinishedCell state = read_finished_cell(out_dir, grid_id, cell);
    if (state.finished()) {
      // A runner killed after its last write leaves its claim behind.
      if (CellClaim::is_stale(claim_path, options.claim_timeout)) fs::remove(claim_path);
      continue;
    }
    auto attempt = CellClaim::acquire(claim_path, options.claim_timeout);
    if (!attempt.claim) {
      ++report.elsewhere;
      CellEvent e = event(CellEvent::Kind::ClaimedElsewhere, cell);
      e.holder = attempt.holder;
      if (on_cell) on_cell(e);
      continue;
    }
    // Another runner may have finished it between our look and our claim.
    if (read_finished_cell(out_dir, grid_id, cell).finished()) continue;
    const std::string problem = state.problem(cell_timing(out_dir, cell));
    if (!problem.empty() && on_cell) {
      CellEvent e = event(CellEvent::Kind::Damaged, cell);
      e.problem = problem;
      on_cell(e);
    }
    const auto t0 = std::chrono::steady_clock::now();
    auto records = cell.scenario.empty()
                       ? run_calibration(config(cell), grid_nominal, grid_truth)
                       : run_calibration(config(cell), scenarios.at(cell.scenario).nominal,
                                         scenarios.at(cell.scenario).true_robot());
    for (auto& r : records) r.repetition = cell.rep;
    // Timing first: the results file is the mark of a finished cell.
    write_file_atomically(cell_timing(out_dir, cell),
                          seal_cell_file(timing_header() + timing_rows(cell.key(), records),
                                         timing_stamp(grid_id, cell)));
    write_file_atomically(results_path,
                          seal_cell_file(results_header() + results_rows(cell.key(), records),
                                         results_stamp(grid_id, cell)));
    ++report.computed;
    if (on_cell) {
      CellEvent e = event(CellEvent::Kind::Computed, cell);
      e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      e.final_position_mm = records.back().errors.position_mm;
      on_cell(e);
    }
  }
  return report;
}

MergeReport merge_experiment(const std::string& dir, const MergeOptions& options) {
  const std::string grid_path = (fs::path(dir) / "grid.toml").string();
  const ExperimentGrid grid = load_grid(grid_path);
  const std::string grid_id = grid_identity(read_file(grid_path));
  std::string results = results_header(), timing = timing_header();
  std::vector<ResultRow> rows;
  MergeReport report;
  const auto cells = grid_cells(grid);
  report.total = cells.size();
  for (const auto& cell : cells) {
    const std::string path = cell_results(dir, cell), timing_path = cell_timing(dir, cell);
    const FinishedCell state = read_finished_cell(dir, grid_id, cell);
    if (!state.results.finished) {
      if (state.results.problem.empty())
        report.missing.push_back(path);
      else
        report.refused.push_back(state.results.problem);
      continue;
    }
    const auto cell_rows = parse_results(state.results.table, path);
    rows.insert(rows.end(), cell_rows.begin(), cell_rows.end());
    results += state.results.table.substr(state.results.table.find('\n') + 1);
    ++report.merged;
    if (state.timing.finished)
      timing += state.timing.table.substr(state.timing.table.find('\n') + 1);
    else
      report.untimed.push_back(state.problem(timing_path));
  }
  if (rows.empty()) throw FileError(dir + ": no finished cells to merge");
  if (!report.complete() && !options.partial) return report;  // nothing written
  write_file_atomically((fs::path(dir) / "results.csv").string(), results);
  write_file_atomically((fs::path(dir) / "timing.csv").string(), timing);
  write_file_atomically((fs::path(dir) / "summary.csv").string(), summary_csv(rows));
  write_file_atomically(
      (fs::path(dir) / "summary.md").string(),
      summary_markdown(rows, grid.name, report.merged, report.total, grid_skips(grid)));
  report.written = true;
  return report;
}

}  // namespace alcal
