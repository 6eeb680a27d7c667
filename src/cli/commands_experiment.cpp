// alcal experiment | merge
#include <fmt/core.h>

#include <cstdio>

#include "alcal/core/error.hpp"
#include "alcal/experiment/runner.hpp"
#include "experiment_command.hpp"

namespace alcal::cli {

namespace {

ExperimentShard parse_shard(const std::string& s) {
  ExperimentShard sh;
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

}  // namespace

void register_experiment_commands(CLI::App& app, std::vector<Command>& out) {
  {
    auto* c = app.add_subcommand(
        "experiment", "Run (a shard of) an experiment grid; finished cells are skipped on rerun");
    struct Opts {
      std::string config, out, shard = "1/1";
      int threads = 0;
      double claim_timeout = 120;
    };
    auto o = std::make_shared<Opts>();
    c->add_option("--config", o->config, "experiment grid (TOML), e.g. data/thesis_grid.toml")
        ->required()
        ->check(CLI::ExistingFile);
    c->add_option("--out", o->out, "output directory (cells/, claims/, grid.toml)")->required();
    c->add_option("--shard", o->shard, "run only shard i of n (cells i, i+n, ...)")
        ->capture_default_str();
    c->add_option("--threads", o->threads,
                  "threads per cell (overrides the grid; results do not depend on it)")
        ->check(CLI::Range(1, 256));
    c->add_option(
         "--claim-timeout", o->claim_timeout,
         "seconds after which another host's claim on a cell without a heartbeat is taken over")
        ->capture_default_str()
        ->check(CLI::Range(1.0, 1e6));
    out.push_back({c, [=] {
                     const ExperimentShard shard = parse_shard(o->shard);
                     RunnerOptions options;
                     options.shard = shard;
                     options.threads = o->threads;
                     options.claim_timeout = o->claim_timeout;
                     const ShardReport report =
                         run_experiment(o->config, o->out, options, [](const CellEvent& e) {
                           switch (e.kind) {
                             case CellEvent::Kind::Computed:
                               fmt::print("[{}/{}] {}: {:.1f} s, final position error {:.3f} mm\n",
                                          e.position, e.shard_cells, e.cell_id, e.seconds,
                                          e.final_position_mm);
                               break;
                             case CellEvent::Kind::ClaimedElsewhere:
                               fmt::print(
                                   "[{}/{}] {}: being computed by {} (pid {}, heartbeat {:.0f} s "
                                   "ago); skipped\n",
                                   e.position, e.shard_cells, e.cell_id, e.holder.host,
                                   e.holder.pid, e.holder.age_seconds);
                               break;
                             case CellEvent::Kind::Damaged:
                               fmt::print("[{}/{}] {}; computing it again\n", e.position,
                                          e.shard_cells, e.problem);
                               break;
                           }
                           std::fflush(stdout);
                         });
                     fmt::print(
                         "shard {}/{}: {} cells, {} run now, {} already finished{}; merge with: "
                         "alcal merge {}\n",
                         shard.index, shard.count, report.cells, report.computed,
                         report.finished_before(),
                         report.elsewhere
                             ? fmt::format(", {} being computed by other runners", report.elsewhere)
                             : "",
                         o->out);
                     for (const auto& line : report.skipped)
                       fmt::print("not run: {} (the grid asks for it)\n", line);
                     return 0;
                   }});
  }
  {
    auto* c = app.add_subcommand(
        "merge",
        "Aggregate the cells of an experiment directory into summary tables; fails, writing "
        "nothing, when a cell is missing or damaged (unless --partial)");
    struct Opts {
      std::string dir;
      bool partial = false;
    };
    auto o = std::make_shared<Opts>();
    c->add_option("dir", o->dir, "experiment directory")->required()->check(CLI::ExistingDirectory);
    c->add_flag("--partial", o->partial,
                "merge the finished cells even when others are missing or damaged (summary.md "
                "says how many of the grid's cells it holds)");
    out.push_back(
        {c, [=] {
           const MergeReport report = merge_experiment(o->dir, {.partial = o->partial});
           // Without --partial an incomplete study is an error, each cell named.
           const char* level = report.written ? "warning" : "error";
           for (const auto& path : report.missing)
             fmt::print(stderr, "alcal: {}: {}: missing (the cell is not finished yet)\n", level,
                        path);
           for (const auto& problem : report.refused)
             fmt::print(stderr, "alcal: {}: {}; not merged (alcal experiment computes it again)\n",
                        level, problem);
           for (const auto& problem : report.untimed)
             fmt::print(stderr,
                        "alcal: {}: {}; its timings are left out (alcal experiment computes the "
                        "cell again)\n",
                        level, problem);
           const std::size_t incomplete =
               report.missing.size() + report.refused.size() + report.untimed.size();
           if (!report.written) {
             fmt::print(stderr,
                        "alcal: error: {}: {} of {} cells are missing or damaged; nothing merged "
                        "(run alcal experiment on the directory again to compute them, or merge "
                        "the {} finished cells with --partial)\n",
                        o->dir, incomplete, report.total, report.merged);
             return 1;
           }
           fmt::print("merged {} of {} cells into {}/summary.csv and summary.md{}\n", report.merged,
                      report.total, o->dir, incomplete ? " (a partial study)" : "");
           return 0;
         }});
  }
}

}  // namespace alcal::cli
