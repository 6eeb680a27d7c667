// alcal experiment | merge
#include <chrono>
#include <filesystem>
#include <map>

#include <fmt/core.h>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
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
  if (c.batch == 0) cfg.pose_counts.assign(g.pose_counts.begin(), g.pose_counts.end());
  return cfg;
}

std::string cell_results(const std::string& dir, const Cell& c) { return (fs::path(dir) / "cells" / (c.id() + ".csv")).string(); }
std::string cell_timing(const std::string& dir, const Cell& c) {
  return (fs::path(dir) / "cells" / (c.id() + ".timing.csv")).string();
}

}  // namespace

void register_experiment_commands(CLI::App& app, std::vector<Command>& out) {
  {
    auto* c = app.add_subcommand("experiment", "Run (a shard of) an experiment grid; finished cells are skipped on rerun");
    struct Opts {
      std::string config, out, shard = "1/1";
      int threads = 0;
    };
    auto o = std::make_shared<Opts>();
    c->add_option("--config", o->config, "experiment grid (TOML), e.g. data/thesis_grid.toml")->required()->check(CLI::ExistingFile);
    c->add_option("--out", o->out, "output directory (cells/, grid.toml)")->required();
    c->add_option("--shard", o->shard, "run only shard i of n (cells i, i+n, ...)")->capture_default_str();
    c->add_option("--threads", o->threads, "threads per cell (overrides the grid; results do not depend on it)")
        ->check(CLI::Range(1, 256));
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
      fs::create_directories(fs::path(o->out) / "cells");
      const std::string text = read_file(o->config), copy = (fs::path(o->out) / "grid.toml").string();
      if (fs::exists(copy) && read_file(copy) != text)
        throw ConfigError(o->out + " holds the results of another grid (" + copy + " differs from " + o->config + ")");
      if (!fs::exists(copy)) write_file_atomically(copy, text);
      // Temporary files of a killed run never carry a final name: remove them.
      for (const auto& e : fs::directory_iterator(fs::path(o->out) / "cells"))
        if (e.path().filename().string().find(".tmp.") != std::string::npos) fs::remove(e.path());
      int mine = 0, done = 0, ran = 0;
      for (std::size_t i = 0; i < cells.size(); ++i) mine += int(i % std::size_t(shard.count)) == shard.index - 1;
      for (std::size_t i = 0; i < cells.size(); ++i) {
        if (int(i % std::size_t(shard.count)) != shard.index - 1) continue;
        const Cell& cell = cells[i];
        ++done;
        if (fs::exists(cell_results(o->out, cell))) continue;
        const auto t0 = std::chrono::steady_clock::now();
        auto records = cell.scenario.empty()
                           ? run_calibration(config(cell), grid_nominal, grid_truth)
                           : run_calibration(config(cell), scenarios.at(cell.scenario).nominal,
                                             scenarios.at(cell.scenario).true_robot());
        for (auto& r : records) r.repetition = cell.rep;
        // Timing first: the results file is the mark of a finished cell.
        write_file_atomically(cell_timing(o->out, cell), timing_header() + timing_rows(cell.key(), records));
        write_file_atomically(cell_results(o->out, cell), results_header() + results_rows(cell.key(), records));
        ++ran;
        fmt::print("[{}/{}] {}: {:.1f} s, final position error {:.3f} mm\n", done, mine, cell.id(),
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                   records.back().errors.position_mm);
        std::fflush(stdout);
      }
      fmt::print("shard {}/{}: {} cells, {} run now, {} already finished; merge with: alcal merge {}\n", shard.index,
                 shard.count, mine, ran, mine - ran, o->out);
      return 0;
    }});
  }
  {
    auto* c = app.add_subcommand("merge", "Aggregate the finished cells of an experiment directory into summary tables");
    auto dir = std::make_shared<std::string>();
    c->add_option("dir", *dir, "experiment directory")->required()->check(CLI::ExistingDirectory);
    out.push_back({c, [=] {
      const ExperimentGrid grid = load_grid((fs::path(*dir) / "grid.toml").string());
      std::string results = results_header(), timing = timing_header();
      std::vector<ResultRow> rows;
      int missing = 0;
      for (const auto& cell : grid_cells(grid)) {
        const std::string path = cell_results(*dir, cell);
        if (!fs::exists(path)) {
          ++missing;
          continue;
        }
        const std::string text = read_file(path);
        const auto cell_rows = parse_results(text, path);
        rows.insert(rows.end(), cell_rows.begin(), cell_rows.end());
        results += text.substr(text.find('\n') + 1);
        if (fs::exists(cell_timing(*dir, cell))) {
          const std::string t = read_file(cell_timing(*dir, cell));
          timing += t.substr(t.find('\n') + 1);
        }
      }
      if (rows.empty()) throw FileError(*dir + ": no finished cells to merge");
      write_file_atomically((fs::path(*dir) / "results.csv").string(), results);
      write_file_atomically((fs::path(*dir) / "timing.csv").string(), timing);
      write_file_atomically((fs::path(*dir) / "summary.csv").string(), summary_csv(rows));
      write_file_atomically((fs::path(*dir) / "summary.md").string(), summary_markdown(rows, grid.name));
      const auto total = grid_cells(grid).size();
      fmt::print("merged {} of {} cells into {}/summary.csv and summary.md\n", total - std::size_t(missing), total, *dir);
      if (missing) fmt::print(stderr, "alcal: warning: {} cells are not finished yet\n", missing);
      return 0;
    }});
  }
}

}  // namespace alcal::cli
