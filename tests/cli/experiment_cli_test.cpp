#include <doctest/doctest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <sstream>
#include <thread>

#include "alcal/io/cell_file.hpp"
#include "alcal/io/experiment.hpp"
#include "test_support.hpp"

using alcal::test::read_text;
using alcal::test::run_cli;
using alcal::test::TempDir;
namespace fs = std::filesystem;

namespace {
const std::string kGrid = alcal::test::data_path("tiny_grid.toml");

std::string run_to_summary(const std::string& dir, const std::string& extra = "") {
  REQUIRE(run_cli("experiment --config " + kGrid + " --out " + dir + extra).status == 0);
  REQUIRE(run_cli("merge " + dir).status == 0);
  return read_text(dir + "/summary.csv");
}

// Every file under a final name in cells/ is a complete cell. A kill during a write may
// leave a temporary file (never under a final name); `allow_temporaries` is false once
// a run has finished, which removes them at its start.
void check_cells_complete(const std::string& dir, bool allow_temporaries) {
  for (const auto& e : fs::directory_iterator(dir + "/cells")) {
    const std::string name = e.path().filename().string();
    CAPTURE(name);
    const bool temporary = name.find(".tmp.") != std::string::npos;
    CHECK((allow_temporaries || !temporary));
    if (temporary || name.ends_with(".timing.csv")) continue;
    const alcal::CellStamp stamp{alcal::grid_identity(read_text(dir + "/grid.toml")),
                                 e.path().stem().string()};
    const auto rows = alcal::parse_results(
        alcal::open_cell_file(read_text(e.path().string()), stamp, name), name);
    CHECK(rows.size() == 3);  // iterations 0..2
  }
}
}  // namespace

TEST_CASE("alcal calibrate writes identical results for 1 and 2 threads, timings apart") {
  TempDir d("cli-calibrate");
  const std::string args =
      "calibrate --method igs --batch 20 --iterations 2 --pool-size 300 --reps 2 --seed 4 "
      "--pretrain-samples 200 --pretrain-epochs 2 --train-epochs 2 ";
  const auto a = run_cli(args + "--threads 1 --out " + d.file("a.csv"), "OMP_NUM_THREADS=1");
  REQUIRE(a.status == 0);
  REQUIRE(run_cli(args + "--threads 2 --out " + d.file("b.csv"), "OMP_NUM_THREADS=2").status == 0);
  CHECK(read_text(d.file("a.csv")) == read_text(d.file("b.csv")));
  CHECK(fs::exists(d.file("a.timing.csv")));
  CHECK(a.output.find("position [mm]") != std::string::npos);
}

TEST_CASE("sharded runs merge to the same bytes as one run, and reruns skip finished cells") {
  TempDir d("cli-shard");
  const std::string whole = run_to_summary(d.file("whole"));
  REQUIRE(run_cli("experiment --config " + kGrid + " --out " + d.file("sharded") + " --shard 2/2")
              .status == 0);
  REQUIRE(run_cli("experiment --config " + kGrid + " --out " + d.file("sharded") + " --shard 1/2")
              .status == 0);
  REQUIRE(run_cli("merge " + d.file("sharded")).status == 0);
  CHECK(read_text(d.file("sharded") + "/summary.csv") == whole);
  CHECK(read_text(d.file("sharded") + "/results.csv") ==
        read_text(d.file("whole") + "/results.csv"));
  const auto rerun = run_cli("experiment --config " + kGrid + " --out " + d.file("whole"));
  CHECK(rerun.output.find("0 run now, 16 already finished") != std::string::npos);
  CHECK(read_text(d.file("whole") + "/summary.md").find("| gsx | 2 | 40 |") != std::string::npos);
}

TEST_CASE("an experiment killed with SIGKILL resumes to the summary of an uninterrupted run" *
          doctest::test_suite("slow")) {
  TempDir d("cli-kill");
  const std::string reference = run_to_summary(d.file("ref"));
  const std::string dir = d.file("killed");
  unsigned seed = 12345;
  for (int kill = 0; kill < 4; ++kill) {
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      const int devnull = ::open("/dev/null", O_WRONLY);
      ::dup2(devnull, 1);
      ::dup2(devnull, 2);
      ::execl(ALCAL_CLI_PATH, "alcal", "experiment", "--config", kGrid.c_str(), "--out",
              dir.c_str(), (char*)nullptr);
      ::_exit(127);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(150 + rand_r(&seed) % 500));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    if (fs::exists(dir + "/cells")) check_cells_complete(dir, true);
  }
  CHECK(run_to_summary(dir) == reference);
  check_cells_complete(dir, false);
}

TEST_CASE("bad grids and options give errors naming the field, and write no results") {
  TempDir d("cli-grid-bad");
  auto fails = [&](const std::string& grid, const std::string& text) {
    alcal::test::write_text(d.file("g.toml"), grid);
    const auto r = run_cli("experiment --config " + d.file("g.toml") + " --out " + d.file("out"));
    CAPTURE(grid);
    CAPTURE(r.output);
    CHECK(r.status != 0);
    CHECK(r.output.find(text) != std::string::npos);
    CHECK_FALSE(fs::exists(d.file("out") + "/cells"));
  };
  const std::string ok =
      "methods = [\"gsx\"]\nmodes = [\"pool\"]\npools = [100]\n[[batch]]\nsize = 10\niterations = "
      "2\n";
  fails("preset = \"fast\"\n" + ok, "g.toml:1: field 'preset': unknown preset 'fast'");
  fails(
      "methods = [\"best\"]\nmodes = [\"pool\"]\npools = [100]\n[[batch]]\nsize = 10\niterations = "
      "2\n",
      "field 'methods': unknown method 'best'");
  fails(
      "methods = [\"gsx\"]\nmodes = [\"pool\"]\npools = [100]\n[[batch]]\nsize = 10\niterations = "
      "0\n",
      "field 'iterations' = 0; must be >= 1");
  fails(
      "methods = [\"gsx\"]\nmodes = [\"pool\"]\npools = [100]\n[[batch]]\nsize = -3\niterations = "
      "2\n",
      "field 'size' = -3; must be >= 1");
  fails(
      "methods = [\"gsx\"]\nmodes = [\"pool\"]\npools = [100]\n[[batch]]\nsize = 60\niterations = "
      "2\n",
      "batch 0: size = 60; batch x iterations (120) is larger than the pool (100)");
  fails("methods = [\"gsx\"]\nmodes = [\"pool\"]\npools = [100]\npose_counts = [10, 5]\n",
        "g.toml:4: field 'pose_counts' = 5; the counts must be >= 1 and strictly increasing");
  fails("methods = [\"gsx\"]\nmodes = [\"pool\"]\npools = [100]\npose_counts = [10, 200]\n",
        "g.toml:4: field 'pose_counts' = 200; more poses than the pool holds (100)");
  fails(ok + "colour = 3\n", "unknown field 'colour'");
  fails("scenarios = [\"" + alcal::test::data_path("scenarios/ur5e_tracker.toml") + "\"]\n" + ok,
        "ur5e_tracker.toml measures target points through a sensor cell; method gsx, model kind "
        "mlp, mode pool cannot run on it: model.kind = mlp");
  fails("methods = [\"gsx\"\n", "g.toml:1:");
  const auto r =
      run_cli("experiment --config " + kGrid + " --out " + d.file("o2") + " --shard 3/2");
  CHECK(r.status != 0);
  CHECK(r.output.find("--shard '3/2': need 1 <= i <= n") != std::string::npos);
  const auto c =
      run_cli("calibrate --method gsx --batch 600 --iterations 2 --pool-size 1000 --out " +
              d.file("r.csv"));
  CHECK(c.status != 0);
  CHECK(c.output.find("--batch = 600; batch x iterations (1200) is larger than the pool (1000)") !=
        std::string::npos);
  CHECK_FALSE(fs::exists(d.file("r.csv")));
  const auto z = run_cli("calibrate --iterations 0 --out " + d.file("r.csv"));
  CHECK(z.output.find("--iterations = 0; must be >= 1") != std::string::npos);
  const auto u = run_cli("calibrate --preset best --out " + d.file("r.csv"));
  CHECK(u.output.find("unknown preset 'best'") != std::string::npos);
}

TEST_CASE(
    "alcal calibrate --scenario runs every model kind and names scenario and model in the "
    "results") {
  TempDir d("cli-scenario");
  const std::string scenario = alcal::test::data_path("scenarios/compliant.toml");
  for (const char* kind : {"mlp", "hybrid", "dh"}) {
    CAPTURE(kind);
    const std::string out = d.file(std::string(kind) + ".csv");
    const auto r = run_cli("calibrate --scenario " + scenario + " --model-kind " + kind +
                           " --method random --pose-counts 10,30 --pool-size 300 "
                           "--pretrain-samples 200 --pretrain-epochs 1 --train-steps 50"
                           " --train-epochs 1 --out " +
                           out);
    REQUIRE(r.status == 0);
    CHECK(r.output.find("model " + std::string(kind) + ", scenario compliant") !=
          std::string::npos);
    const auto rows = alcal::parse_results(read_text(out), out);
    REQUIRE(rows.size() == 3);
    CHECK(rows[2].key.scenario == "compliant");
    CHECK(rows[2].key.model == kind);
    CHECK(rows[2].key.batch == 0);
    CHECK(rows[2].record.n_train == 30);
  }
}

TEST_CASE("alcal calibrate rejects conflicting or unknown realistic-robot options") {
  TempDir d("cli-scenario-bad");
  const std::string scenario = alcal::test::data_path("scenarios/compliant.toml"),
                    out = d.file("r.csv");
  using alcal::test::check_cli_fails;
  check_cli_fails("calibrate --scenario " + scenario + " --noise-pos 1 --out " + out,
                  "--noise-pos excludes --scenario", out);
  check_cli_fails("calibrate --model-kind gp --out " + out,
                  "unknown model kind 'gp' (valid: mlp, hybrid, dh)", out);
  check_cli_fails("calibrate --model-kind dh --method mcd --out " + out,
                  "--method = mcd; model kind dh has no network", out);
  check_cli_fails("calibrate --pose-counts 20,10 --out " + out,
                  "--pose-counts = 10; the counts must be >= 1 and strictly increasing", out);
  check_cli_fails("calibrate --hybrid-base truth --out " + out,
                  "--hybrid-base: unknown value 'truth'", out);
  const std::string bad = d.file("bad.toml");
  alcal::test::write_text(bad, "[errors]\nbacklash = 1\n");
  check_cli_fails("calibrate --scenario " + bad + " --out " + out,
                  "bad.toml:2: [errors]: unknown field 'backlash'", out);
}

TEST_CASE(
    "a scenario grid runs scenario x model-kind cells, resumes and merges per scenario and model") {
  TempDir d("cli-realistic");
  const std::string grid = alcal::test::data_path("tiny_realistic_grid.toml");
  REQUIRE(run_cli("experiment --config " + grid + " --out " + d.file("a")).status == 0);
  CHECK(fs::exists(d.file("a/cells/compliant_hybrid_gsx_pool_b0_p500_r1.csv")));
  CHECK(fs::exists(d.file("a/cells/compliant_dh_random_pool_b0_p500_r0.csv")));
  REQUIRE(run_cli("merge " + d.file("a")).status == 0);
  const std::string summary = read_text(d.file("a/summary.csv"));
  CHECK(summary.find(",compliant,hybrid\n") != std::string::npos);
  CHECK(summary.find(",compliant,dh\n") != std::string::npos);
  CHECK(read_text(d.file("a/summary.md"))
            .find("## scenario compliant, model dh, pool mode, pose-count schedule, pool 500") !=
        std::string::npos);
  // The same grid sharded in two gives the same bytes.
  REQUIRE(
      run_cli("experiment --config " + grid + " --out " + d.file("b") + " --shard 1/2").status ==
      0);
  REQUIRE(
      run_cli("experiment --config " + grid + " --out " + d.file("b") + " --shard 2/2").status ==
      0);
  REQUIRE(run_cli("merge " + d.file("b")).status == 0);
  CHECK(read_text(d.file("b/summary.csv")) == summary);
}

namespace {
// The given column of a CSV table, by header name.
std::vector<std::string> csv_column(const std::string& table, const std::string& name) {
  std::istringstream in(table);
  std::string line, field;
  std::getline(in, line);
  std::stringstream hs(line);
  int col = -1;
  for (int i = 0; std::getline(hs, field, ','); ++i)
    if (field == name) col = i;
  REQUIRE(col >= 0);
  std::vector<std::string> out;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    for (int i = 0; std::getline(ls, field, ','); ++i)
      if (i == col) out.push_back(field);
  }
  return out;
}
}  // namespace

TEST_CASE("a grid over a tracker-cell scenario gives calibrate --scenario's target errors") {
  TempDir d("cli-grid-cell");
  const std::string scenario = alcal::test::data_path("scenarios/ur5e_tracker.toml");
  alcal::test::write_text(d.file("g.toml"),
                          "scenarios = [\"" + scenario +
                              "\"]\nmodel_kinds = [\"dh\"]\nmethods = [\"maxdet\"]\nmodes = "
                              "[\"pool\"]\npools = [150]\npose_counts = "
                              "[12, 24]\nrepetitions = 2\nseed = 5\n");
  REQUIRE(run_cli("experiment --config " + d.file("g.toml") + " --out " + d.file("out")).status ==
          0);
  const auto merged = run_cli("merge " + d.file("out"));
  REQUIRE(merged.status == 0);
  const std::string targets = read_text(d.file("out/targets.csv"));
  const std::string results = read_text(d.file("out/results.csv"));
  CHECK(read_text(d.file("out/summary.md")).find("Target errors through a sensor cell") !=
        std::string::npos);
  // Independently: calibrate on the scenario, repetition r being the grid's cell r (maxdet:
  // its design reads the sensor's rows, previewed for each repetition).
  for (const char* method : {"maxdet"}) {
    CAPTURE(method);
    const std::string out = d.file(std::string(method) + ".csv");
    REQUIRE(run_cli(std::string("calibrate --scenario ") + scenario + " --method " + method +
                    " --pool-size 150 --pose-counts 12,24 --reps 2 --seed 5 "
                    "--out " +
                    out)
                .status == 0);
    const std::string own = read_text(out);
    std::vector<std::string> grid_mean, grid_p95, grid_position;
    const auto methods = csv_column(targets, "method"), means = csv_column(targets, "mean_mm"),
               p95 = csv_column(targets, "p95_mm");
    const auto result_methods = csv_column(results, "method"),
               positions = csv_column(results, "position_mm");
    for (std::size_t i = 0; i < methods.size(); ++i)
      if (methods[i] == method) grid_mean.push_back(means[i]), grid_p95.push_back(p95[i]);
    for (std::size_t i = 0; i < result_methods.size(); ++i)
      if (result_methods[i] == method) grid_position.push_back(positions[i]);
    CHECK(grid_mean.size() == 4);
    CHECK(grid_mean == csv_column(own, "mean_mm"));
    CHECK(grid_p95 == csv_column(own, "p95_mm"));
    CHECK(grid_position == grid_mean);  // the results' position is the mean target error
  }
}
