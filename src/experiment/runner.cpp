#include "alcal/experiment/runner.hpp"

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <tuple>

#include "alcal/calib/replay.hpp"
#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/experiment/optimizer.hpp"
#include "alcal/io/cell_file.hpp"
#include "alcal/io/exact_number.hpp"
#include "alcal/io/measurement_csv.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/io/robot_source.hpp"
#include "alcal/io/scenario_file.hpp"
#include "alcal/io/sensor_cell_file.hpp"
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
// A cell of a scenario with a sensor cell: its per-target errors beside the results.
std::string cell_targets(const std::string& dir, const Cell& c) {
  return (fs::path(dir) / "cells" / (c.id() + ".targets.csv")).string();
}

// The target errors of the cells measured through a sensor cell: the test rows' mean,
// rms, p95 and max target error of every iteration (the results table's position_mm is
// the mean), keyed like the results.
const char* const kTargetsHeader =
    "method,mode,batch,pool,rep,iteration,n_train,rows,rejected,test_rows,mean_mm,rms_mm,p95_mm,"
    "max_mm,mean_deg,p95_deg,max_deg,regime,lack_of_fit,scenario,model\n";
std::string targets_rows(const CellKey& k, const std::vector<ReplayRecord>& records) {
  std::string s;
  for (const ReplayRecord& r : records)
    s += k.method + "," + k.mode + "," + std::to_string(k.batch) + "," + std::to_string(k.pool) +
         "," + std::to_string(r.repetition) + "," + std::to_string(r.iteration) + "," +
         std::to_string(r.poses) + "," + std::to_string(r.rows) + "," + std::to_string(r.rejected) +
         "," + std::to_string(r.test.n) + "," + exact_number(r.test.mean_mm) + "," +
         exact_number(r.test.rms_mm) + "," + exact_number(r.test.p95_mm) + "," +
         exact_number(r.test.max_mm) + "," + exact_number(r.test.mean_deg) + "," +
         exact_number(r.test.p95_deg) + "," + exact_number(r.test.max_deg) + "," + r.design_regime +
         "," + exact_number(r.lack_of_fit) + "," + k.scenario + "," + k.model + "\n";
  return s;
}

// summary.md's part for targets.csv: mean ± SEM over repetitions of each statistic, per
// scenario, model kind, method and iteration.
std::string targets_summary(const std::string& table) {
  // scenario, model, mode, batch, pool, method (in the grid's order: the cells'), iteration
  // -> n_train, rows of statistics
  using Key = std::tuple<std::string, std::string, std::string, std::string, std::string, int,
                         std::string, int>;
  std::map<std::string, int> method_order;
  std::map<Key, std::pair<std::string, std::vector<std::array<double, 4>>>> by;
  std::istringstream in(table);
  std::string line;
  std::getline(in, line);  // the header
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ',')) f.push_back(field);
    if (f.size() < 21) continue;  // the cells' files were sealed: not reached
    const int order = method_order.emplace(f[0], int(method_order.size())).first->second;
    auto& entry = by[Key{f[19], f[20], f[1], f[2], f[3], order, f[0], std::stoi(f[5])}];
    entry.first = f[6];
    entry.second.push_back(
        {std::stod(f[10]), std::stod(f[11]), std::stod(f[12]), std::stod(f[13])});
  }
  std::string s =
      "\n## Target errors through a sensor cell (targets.csv)\n\nThe test rows' target-point "
      "error [mm], mean ± standard error over repetitions of each repetition's statistic; the "
      "tables above show the mean as position.\n\n| scenario | model | mode | method | iteration "
      "| n_train | mean | rms | p95 | max |\n|---|---|---|---|---|---|---|---|---|---|\n";
  char buf[160];
  for (const auto& [k, entry] : by) {
    const auto& rows = entry.second;
    const double n = double(rows.size());
    s += "| " + std::get<0>(k) + " | " + std::get<1>(k) + " | " + std::get<2>(k) + " | " +
         std::get<6>(k) + " | " + std::to_string(std::get<7>(k)) + " | " + entry.first + " |";
    for (std::size_t j = 0; j < 4; ++j) {
      double mean = 0, ss = 0;
      for (const auto& r : rows) mean += r[j] / n;
      for (const auto& r : rows) ss += (r[j] - mean) * (r[j] - mean);
      const double sem = rows.size() > 1 ? std::sqrt(ss / (n - 1) / n) : 0.0;
      std::snprintf(buf, sizeof buf, " %.4f ± %.4f |", mean, sem);
      s += buf;
    }
    s += "\n";
  }
  return s;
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
CellStamp targets_stamp(const std::string& grid_id, const Cell& c) {
  return {grid_id, c.id() + ".targets"};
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

// A grid's replay read: its robot, log, cell and loop settings, and its pool's size
// (the configurations outside the test set, the same for every repetition).
struct LoadedReplay {
  RobotSource robot;
  MeasurementSet log;
  SensorCell cell;
  ReplaySettings settings;
  long pool = 0;
};
LoadedReplay load_replay(const ExperimentGrid::Replay& p) {
  LoadedReplay l{load_robot_source(p.robot, UrdfOptions{p.base_link, p.tip_link}), {}, {}, {}, 0};
  l.log = read_measurements(p.measurements, {.dof = l.robot.chain.dof(),
                                             .joint_names = joint_names(l.robot),
                                             .length_scale = length_unit_scale(p.length_unit)})
              .set;
  if (!p.cell.empty()) l.cell = load_sensor_cell(p.cell);
  l.settings.test_fraction = p.test_fraction;
  l.settings.identification.reject_sigma = p.reject_sigma;
  l.settings.identification.link_names = link_names(l.robot);
  l.pool = long(replay_split(l.log, p.test_fraction, 0, 0).pool.size());
  return l;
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
    scenarios.emplace(path, std::move(scenario));
  }
  std::vector<LoadedReplay> replays;
  for (const auto& p : grid.replays) try {
      replays.push_back(load_replay(p));
    } catch (const ConfigError& e) {
      throw ConfigError(grid_path + ": replay " + p.name + ": " + e.what());
    }
  // A replay, and a scenario with a sensor cell, run the loop on target rows
  // (calib/replay.hpp).
  auto measures_targets = [&](const Cell& cell) {
    return cell.replay >= 0 ||
           (!cell.scenario.empty() && scenarios.at(cell.scenario).cell.has_value());
  };
  auto config = [&](const Cell& cell) {
    CalibrationConfig c = cell_config(
        grid, cell,
        cell.scenario.empty() ? grid.base.config.noise : scenarios.at(cell.scenario).noise);
    // A replay's candidates: its log's configurations outside the test set.
    if (cell.replay >= 0 && c.selection.mode == SelectionMode::Pool)
      c.selection.pool_size = replays[std::size_t(cell.replay)].pool;
    return c;
  };
  for (const auto& cell : cells) try {  // fail before any work
      if (!measures_targets(cell)) {
        validate(config(cell));
        continue;
      }
      try {
        const CalibrationConfig c = config(cell);
        validate_row_loop(c);
        validate_member("schedule", [&] { validate_fits_pool(c.schedule, c.selection.pool_size); });
      } catch (const ConfigError& e) {  // the pair, not a settings key, cannot run
        throw ConfigError((cell.replay >= 0 ? "replay " + cell.scenario_name + " replays"
                                            : "scenario " + cell.scenario + " measures") +
                          " target points through a sensor cell; method " + to_string(cell.method) +
                          ", model kind " + to_string(cell.model) + ", mode " +
                          to_string(cell.mode) + " cannot run on it: " + e.what());
      }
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
    std::vector<IterationRecord> records;
    if (measures_targets(cell)) {
      std::vector<ReplayRecord> rows;
      if (cell.replay >= 0) {
        const LoadedReplay& l = replays[std::size_t(cell.replay)];
        rows = run_replay(config(cell), l.settings, l.robot.chain, l.log, l.cell);
      } else {
        const Scenario& sc = scenarios.at(cell.scenario);
        rows = run_simulated_cell(config(cell), ReplaySettings{}, sc.nominal, sc.true_robot(),
                                  *sc.cell, sc.sensor);
      }
      for (auto& r : rows) r.repetition = cell.rep;
      for (const auto& r : rows) records.push_back(iteration_record(r));
      write_file_atomically(cell_targets(out_dir, cell),
                            seal_cell_file(kTargetsHeader + targets_rows(cell.key(), rows),
                                           targets_stamp(grid_id, cell)));
    } else {
      records = cell.scenario.empty()
                    ? run_calibration(config(cell), grid_nominal, grid_truth)
                    : run_calibration(config(cell), scenarios.at(cell.scenario).nominal,
                                      scenarios.at(cell.scenario).true_robot());
    }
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
  std::string results = results_header(), timing = timing_header(), targets = kTargetsHeader;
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
    // Written before the results: a finished cell of a sensor cell's scenario has it.
    const CellState cell_targets_state =
        read_cell(cell_targets(dir, cell), targets_stamp(grid_id, cell));
    if (!cell_targets_state.problem.empty()) report.refused.push_back(cell_targets_state.problem);
    if (cell_targets_state.finished)
      targets += cell_targets_state.table.substr(cell_targets_state.table.find('\n') + 1);
  }
  if (rows.empty()) throw FileError(dir + ": no finished cells to merge");
  if (!report.complete() && !options.partial) return report;  // nothing written
  write_file_atomically((fs::path(dir) / "results.csv").string(), results);
  write_file_atomically((fs::path(dir) / "timing.csv").string(), timing);
  write_file_atomically((fs::path(dir) / "summary.csv").string(), summary_csv(rows));
  const bool any_targets = targets.size() > std::string(kTargetsHeader).size();
  if (any_targets) write_file_atomically((fs::path(dir) / "targets.csv").string(), targets);
  write_file_atomically(
      (fs::path(dir) / "summary.md").string(),
      summary_markdown(rows, grid.name, report.merged, report.total, grid_skips(grid)) +
          (any_targets ? targets_summary(targets) : ""));
  report.written = true;
  return report;
}

}  // namespace alcal
