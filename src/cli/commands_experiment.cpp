// alcal experiment | merge
#include <chrono>
#include <filesystem>
#include <map>

#include <fmt/core.h>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/cell_claim.hpp"
#include "alcal/io/cell_file.hpp"
#include "alcal/io/experiment.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/io/scenario_file.hpp"
#include "experiment_command.hpp"

namespace fs = std::filesystem;

namespace alcal::cli {

namespace {

struct Shard {
  int index = 1, count = 1;
};

Shard parse_shard(const std::string& s) {
  Shard sh;
  const auto slash = s.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument("");
    std::size_t a = 0, b = 0;
    sh.index = std::stoi(s.substr(0, slash), &a);
    sh.count = std::stoi(s.substr(slash + 1), &b);
    if (a != slash || b != s.size() - slash - 1) throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw ConfigError("--shard '" + s + "': expected i/n, e.g. 2/8");
  }
  if (sh.count < 1 || sh.index < 1 || sh.index > sh.count)
    throw ConfigError("--shard '" + s + "': need 1 <= i <= n");
  return sh;
}

// `noise`: the cell's scenario's, or the grid's.
CalibrationConfig cell_config(const ExperimentGrid& g, const Cell& c, const MeasurementNoise& noise) {
  CalibrationConfig cfg;
  cfg.preset = preset_by_name(g.preset);
  apply(g.overrides, cfg.preset);
  cfg.method = method_from_string(c.method);
  cfg.query_mode = c.mode == "query";
  cfg.batch = c.batch;
  cfg.iterations = c.iterations;
  if (!cfg.query_mode) cfg.pool_size = c.pool;
  cfg.repetitions = 1;
  cfg.seed = g.seed + std::uint64_t(c.rep);  // the same seed as repetition c.rep of one run
  cfg.test_size = g.test_size;
  cfg.query_evaluations = g.query_evaluations;
  cfg.query_seconds = g.query_seconds;
  cfg.minimizer = minimizer_by_name(g.optimizer, cfg.direct_mode);
  cfg.normalize_inputs = g.normalize;
  cfg.route_batches = g.route;
  cfg.stopping = g.stopping;
  cfg.diverse_candidates = g.diverse_m;
  cfg.uncertainty_weight = g.uncertainty_weight;
  cfg.movement_penalty = g.movement_penalty;
  cfg.noise = noise;
  cfg.threads = g.threads;
  cfg.model_kind = model_kind_from_string(c.model);
  cfg.hybrid_on_nominal = g.hybrid_on_nominal;
  if (is_design_method(cfg.method)) cfg.design = g.design;  // the others take no features
  if (c.batch == 0) cfg.pose_counts.assign(g.pose_counts.begin(), g.pose_counts.end());
  return cfg;
}

std::string cell_results(const std::string& dir, const Cell& c) { return (fs::path(dir) / "cells" / (c.id() + ".csv")).string(); }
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
CellStamp timing_stamp(const std::string& grid_id, const Cell& c) { return {grid_id, c.id() + ".timing"}; }

void remove_abandoned_temporaries(const fs::path& dir, double stale_after) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos &&
        is_abandoned_temporary(e.path().string(), stale_after))
      fs::remove(e.path());
}

}  // namespace

void register_experiment_commands(CLI::App& app, std::vector<Command>& out) {
  {
    auto* c = app.add_subcommand("experiment", "Run (a shard of) an experiment grid; finished cells are skipped on rerun");
    struct Opts {
      std::string config, out, shard = "1/1";
      int threads = 0;
      double claim_timeout = 120;
    };
    auto o = std::make_shared<Opts>();
    c->add_option("--config", o->config, "experiment grid (TOML), e.g. data/thesis_grid.toml")->required()->check(CLI::ExistingFile);
    c->add_option("--out", o->out, "output directory (cells/, claims/, grid.toml)")->required();
    c->add_option("--shard", o->shard, "run only shard i of n (cells i, i+n, ...)")->capture_default_str();
    c->add_option("--threads", o->threads, "threads per cell (overrides the grid; results do not depend on it)")
        ->check(CLI::Range(1, 256));
    c->add_option("--claim-timeout", o->claim_timeout,
                  "seconds after which another host's claim on a cell without a heartbeat is taken over")
        ->capture_default_str()
        ->check(CLI::Range(1.0, 1e6));
    out.push_back({c, [=] {
      const Shard shard = parse_shard(o->shard);
      ExperimentGrid grid = load_grid(o->config);
      if (o->threads > 0) grid.threads = o->threads;
      const DhChain grid_nominal = grid.robot.empty() ? default_robot() : load_robot(grid.robot);
      const TrueRobot grid_truth = grid.true_robot.empty() ? grid_nominal : load_robot(grid.true_robot);
      const auto cells = grid_cells(grid);
      std::map<std::string, Scenario> scenarios;  // each file read once
      for (const auto& path : grid.scenarios) scenarios.emplace(path, load_scenario(path));
      auto config = [&](const Cell& cell) {
        return cell_config(grid, cell, cell.scenario.empty() ? grid.noise : scenarios.at(cell.scenario).noise);
      };
      for (const auto& cell : cells) validate(config(cell));  // fail before any work
      const fs::path dir(o->out), cells_dir = dir / "cells", claims_dir = dir / "claims";
      fs::create_directories(cells_dir);
      fs::create_directories(claims_dir);
      const std::string text = read_file(o->config), copy = (dir / "grid.toml").string();
      if (fs::exists(copy) && read_file(copy) != text)
        throw ConfigError(o->out + " holds the results of another grid (" + copy + " differs from " + o->config + ")");
      if (!fs::exists(copy)) write_file_atomically(copy, text);
      const std::string grid_id = grid_identity(text);
      // Temporary files of killed runners never carry a final name: remove them (not
      // those a live runner is writing).
      remove_abandoned_temporaries(dir, o->claim_timeout);
      remove_abandoned_temporaries(cells_dir, o->claim_timeout);
      int mine = 0, done = 0, ran = 0, others = 0;
      for (std::size_t i = 0; i < cells.size(); ++i) mine += int(i % std::size_t(shard.count)) == shard.index - 1;
      for (std::size_t i = 0; i < cells.size(); ++i) {
        if (int(i % std::size_t(shard.count)) != shard.index - 1) continue;
        const Cell& cell = cells[i];
        ++done;
        const std::string results_path = cell_results(o->out, cell), claim_path = (claims_dir / (cell.id() + ".claim")).string();
        const CellState state = read_cell(results_path, results_stamp(grid_id, cell));
        if (state.finished) {
          // A runner killed after its last write leaves its claim behind.
          if (CellClaim::is_stale(claim_path, o->claim_timeout)) fs::remove(claim_path);
          continue;
        }
        auto attempt = CellClaim::acquire(claim_path, o->claim_timeout);
        if (!attempt.claim) {
          ++others;
          fmt::print("[{}/{}] {}: being computed by {} (pid {}, heartbeat {:.0f} s ago); skipped\n", done, mine, cell.id(),
                     attempt.holder.host, attempt.holder.pid, attempt.holder.age_seconds);
          continue;
        }
        // Another runner may have finished it between our look and our claim.
        if (read_cell(results_path, results_stamp(grid_id, cell)).finished) continue;
        if (!state.problem.empty()) fmt::print("[{}/{}] {}; computing it again\n", done, mine, state.problem);
        const auto t0 = std::chrono::steady_clock::now();
        auto records = cell.scenario.empty()
                           ? run_calibration(config(cell), grid_nominal, grid_truth)
                           : run_calibration(config(cell), scenarios.at(cell.scenario).nominal,
                                             scenarios.at(cell.scenario).true_robot());
        for (auto& r : records) r.repetition = cell.rep;
        // Timing first: the results file is the mark of a finished cell.
        write_file_atomically(cell_timing(o->out, cell),
                              seal_cell_file(timing_header() + timing_rows(cell.key(), records), timing_stamp(grid_id, cell)));
        write_file_atomically(results_path, seal_cell_file(results_header() + results_rows(cell.key(), records),
                                                           results_stamp(grid_id, cell)));
        ++ran;
        fmt::print("[{}/{}] {}: {:.1f} s, final position error {:.3f} mm\n", done, mine, cell.id(),
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                   records.back().errors.position_mm);
        std::fflush(stdout);
      }
      fmt::print("shard {}/{}: {} cells, {} run now, {} already finished{}; merge with: alcal merge {}\n", shard.index,
                 shard.count, mine, ran, mine - ran - others,
                 others ? fmt::format(", {} being computed by other runners", others) : "", o->out);
      return 0;
    }});
  }
  {
    auto* c = app.add_subcommand("merge", "Aggregate the finished cells of an experiment directory into summary tables");
    auto dir = std::make_shared<std::string>();
    c->add_option("dir", *dir, "experiment directory")->required()->check(CLI::ExistingDirectory);
    out.push_back({c, [=] {
      const std::string grid_path = (fs::path(*dir) / "grid.toml").string();
      const ExperimentGrid grid = load_grid(grid_path);
      const std::string grid_id = grid_identity(read_file(grid_path));
      std::string results = results_header(), timing = timing_header();
      std::vector<ResultRow> rows;
      int missing = 0, refused = 0;
      for (const auto& cell : grid_cells(grid)) {
        const std::string path = cell_results(*dir, cell);
        const CellState state = read_cell(path, results_stamp(grid_id, cell));
        if (!state.finished) {
          if (state.problem.empty()) {
            ++missing;
          } else {
            ++refused;
            fmt::print(stderr, "alcal: warning: {}; not merged (alcal experiment computes it again)\n", state.problem);
          }
          continue;
        }
        const auto cell_rows = parse_results(state.table, path);
        rows.insert(rows.end(), cell_rows.begin(), cell_rows.end());
        results += state.table.substr(state.table.find('\n') + 1);
        const CellState t = read_cell(cell_timing(*dir, cell), timing_stamp(grid_id, cell));
        if (t.finished) timing += t.table.substr(t.table.find('\n') + 1);
        else if (!t.problem.empty()) fmt::print(stderr, "alcal: warning: {}; its timings are left out\n", t.problem);
      }
      if (rows.empty()) throw FileError(*dir + ": no finished cells to merge");
      write_file_atomically((fs::path(*dir) / "results.csv").string(), results);
      write_file_atomically((fs::path(*dir) / "timing.csv").string(), timing);
      write_file_atomically((fs::path(*dir) / "summary.csv").string(), summary_csv(rows));
      write_file_atomically((fs::path(*dir) / "summary.md").string(), summary_markdown(rows, grid.name));
      const auto total = grid_cells(grid).size();
      fmt::print("merged {} of {} cells into {}/summary.csv and summary.md\n", total - std::size_t(missing + refused), total,
                 *dir);
      if (missing) fmt::print(stderr, "alcal: warning: {} cells are not finished yet\n", missing);
      if (refused) fmt::print(stderr, "alcal: warning: {} damaged or foreign cells were not merged\n", refused);
      return 0;
    }});
  }
}

}  // namespace alcal::cli
