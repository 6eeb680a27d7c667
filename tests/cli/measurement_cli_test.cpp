// identify and eval on a simulated tracker log, through the command line.
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <sstream>
#include <vector>

#include "alcal/io/exact_number.hpp"
#include "alcal/io/measurement_csv.hpp"
#include "alcal/io/scenario_file.hpp"
#include "alcal/io/sensor_cell_file.hpp"
#include "test_support.hpp"

using alcal::test::check_cli_fails;
using alcal::test::read_text;
using alcal::test::run_cli;
using alcal::test::TempDir;
using alcal::test::write_text;

namespace {

// A tracker 3 m from the iCub arm's base, turned about two axes, and three reflectors.
const char* kTrueCell = R"([sensor]
xyz_mm = [2500.0, -1200.0, 900.0]
quat_wxyz = [0.6, 0.2, -0.3, 0.714142842854285]
[[target]]
id = 0
offset_mm = [40.0, 10.0, 30.0]
[[target]]
id = 1
offset_mm = [-20.0, 35.0, 15.0]
[[target]]
id = 2
offset_mm = [5.0, -30.0, 45.0]
)";

// Simulates a log of `n` configurations of a perturbed arm (seed) into `out`.
void simulate(const TempDir& d, int n, int seed, const std::string& out) {
  REQUIRE(run_cli("perturb --seed 4 --sigma-a 1 --sigma-d 1 --sigma-alpha 0.3 --sigma-offset 0.3 "
                  "--out " +
                  d.file("true.toml"))
              .status == 0);
  write_text(d.file("true_cell.toml"), kTrueCell);
  const auto r = run_cli("sample --n " + std::to_string(n) + " --seed " + std::to_string(seed) +
                         " --label --true-robot " + d.file("true.toml") +
                         " --noise-pos 0.02 --cell " + d.file("true_cell.toml") + " --out " + out);
  REQUIRE_MESSAGE(r.status == 0, r.output);
}

// Rows of an errors CSV as text fields (its angle columns are nan for point targets).
std::vector<std::vector<std::string>> csv_rows(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(read_text(path));
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> fields;
    std::istringstream l(line);
    for (std::string f; std::getline(l, f, ',');) fields.push_back(f);
    rows.push_back(fields);
  }
  return rows;
}

}  // namespace

TEST_CASE("alcal identify --measurements and eval: a tracker log to a calibrated robot and cell") {
  TempDir d("cli-measure");
  simulate(d, 80, 1, d.file("train.csv"));
  simulate(d, 100, 2, d.file("test.csv"));
  const auto id = run_cli("identify --measurements " + d.file("train.csv") + " --out " +
                          d.file("id.toml") + " --cell-out " + d.file("cell.toml"));
  REQUIRE_MESSAGE(id.status == 0, id.output);
  CHECK(id.output.find("observability: rank") != std::string::npos);
  CHECK(std::filesystem::exists(d.file("id.observability.json")));
  // Before: the nominal arm with its cell fitted; after: the identified arm.
  REQUIRE(run_cli("identify --measurements " + d.file("train.csv") + " --hold-kinematics " +
                  "--cell-out " + d.file("cell0.toml"))
              .status == 0);
  REQUIRE(run_cli("eval --cell " + d.file("cell0.toml") + " --measurements " + d.file("test.csv") +
                  " --out " + d.file("before.csv"))
              .status == 0);
  const auto ev =
      run_cli("eval --robot " + d.file("id.toml") + " --cell " + d.file("cell.toml") +
              " --measurements " + d.file("test.csv") + " --out " + d.file("after.csv"));
  REQUIRE_MESSAGE(ev.status == 0, ev.output);
  const auto before = csv_rows(d.file("before.csv")), after = csv_rows(d.file("after.csv"));
  REQUIRE(after.size() == 5);  // the header, three targets, then all of them
  CHECK(after[0].size() == 9);
  CHECK(after[0][0] == "target");
  CHECK(after[4][0] == "-1");
  CHECK(after[4][6] == "nan");
  REQUIRE(before.size() == 5);
  const double mean_after = std::stod(after[4][2]), mean_before = std::stod(before[4][2]);
  CAPTURE(mean_before);
  CAPTURE(mean_after);
  CHECK(mean_after < 0.05);  // the noise is 0.02 mm per axis
  CHECK(mean_before > 10 * mean_after);
  // The identified cell holds the true frame (the DH gauge: joint 1's zero and d held).
  const alcal::SensorCell truth = alcal::parse_sensor_cell(kTrueCell, "true");
  const alcal::SensorCell found = alcal::load_sensor_cell(d.file("cell.toml"));
  CHECK(found.stations.front().outcome == alcal::BlockOutcome::Identified);
  CHECK(found.stations.front().state == alcal::BlockState::Known);
  CHECK((found.stations.front().base_from_sensor.R - truth.stations.front().base_from_sensor.R)
            .norm() < 0.05);
}

TEST_CASE("alcal identify --measurements: a log in metres stops, text columns are left unread") {
  TempDir d("cli-measure-units");
  simulate(d, 40, 5, d.file("m.csv"));
  // The same log in metres, and with a text column (a pose's name).
  std::istringstream in(read_text(d.file("m.csv")));
  std::string line, metres, named;
  for (int n = 0; std::getline(in, line); ++n) {
    std::vector<std::string> f;
    std::istringstream l(line);
    for (std::string c; std::getline(l, c, ',');) f.push_back(c);
    named += line + (n == 0 ? ",name\n" : ",pose" + std::to_string(n) + "\n");
    for (std::size_t c = 0; c < f.size(); ++c) {
      const bool xyz = n > 0 && (f.size() - c == 2 || f.size() - c == 3 || f.size() - c == 4);
      metres += (c ? "," : "") + (xyz ? std::to_string(std::stod(f[c]) / 1000) : f[c]);
    }
    metres += "\n";
  }
  write_text(d.file("metres.csv"), metres);
  write_text(d.file("named.csv"), named);
  const std::string out = " --out " + d.file("id.toml") + " --cell-out " + d.file("cell.toml");
  check_cli_fails("identify --measurements " + d.file("metres.csv") + out, "probably not in mm",
                  d.file("cell.toml"));
  REQUIRE(run_cli("identify --measurements " + d.file("metres.csv") + " --length-unit m" + out)
              .status == 0);
  const auto r = run_cli("identify --measurements " + d.file("named.csv") + out);
  CHECK(r.status == 0);
  CHECK(r.output.find("column 'name' is not read") != std::string::npos);
}

TEST_CASE("alcal identify --measurements writes the same bytes for 1 and 2 threads") {
  TempDir d("cli-measure-threads");
  simulate(d, 40, 3, d.file("m.csv"));
  for (const char* threads : {"1", "2"}) {
    const std::string tag = threads;
    REQUIRE(run_cli("identify --measurements " + d.file("m.csv") + " --out " +
                        d.file("id" + tag + ".toml") + " --cell-out " + d.file("c" + tag + ".toml"),
                    std::string("OMP_NUM_THREADS=") + threads)
                .status == 0);
  }
  CHECK(read_text(d.file("id1.toml")) == read_text(d.file("id2.toml")));
  CHECK(read_text(d.file("c1.toml")) == read_text(d.file("c2.toml")));
  CHECK(read_text(d.file("id1.observability.json")) == read_text(d.file("id2.observability.json")));
}

TEST_CASE("alcal identify and eval reject bad measurement files and cells, writing nothing") {
  TempDir d("cli-measure-bad");
  const std::string q = "q0,q1,q2,q3,q4,q5,q6";
  write_text(d.file("nox.csv"), q + ",target,y,z\n0,10,0,20,0,-10,0,0,1,2\n");
  write_text(d.file("joints.csv"), "q0,q1,q2,q3,q4,q5,target,x,y,z\n0,10,0,20,0,-10,0,1,2,3\n");
  write_text(d.file("nan.csv"),
             q + ",target,x,y,z\n0,10,0,20,0,-10,0,0,1,2,3\n0,10,0,20,0,-10,0,0,nan,2,3\n");
  write_text(d.file("quat.csv"),
             q + ",target,x,y,z,qw,qx,qy,qz\n0,10,0,20,0,-10,0,0,1,2,3,1,1,0,0\n");
  write_text(d.file("target.csv"), q + ",target,x,y,z\n0,10,0,20,0,-10,0,1.5,1,2,3\n");
  write_text(d.file("config.csv"),
             q + ",config,x,y,z\n0,10,0,20,0,-10,0,4,1,2,3\n0,11,0,20,0,-10,0,4,1,2,3\n");
  write_text(d.file("badcell.toml"), "[sensor]\nstate = \"maybe\"\n");
  write_text(d.file("keycell.toml"), "[[target]]\nid = 0\noffset = [1, 2, 3]\n");
  const std::string out = " --out " + d.file("id.toml") + " --cell-out " + d.file("cell.toml");
  check_cli_fails("identify --measurements " + d.file("nox.csv") + out,
                  "nox.csv:1: missing column 'x'", d.file("cell.toml"));
  check_cli_fails("identify --measurements " + d.file("joints.csv") + out,
                  "missing joint column 'q6'", d.file("cell.toml"));
  check_cli_fails("identify --measurements " + d.file("nan.csv") + out,
                  "nan.csv:3:", d.file("cell.toml"));
  check_cli_fails("identify --measurements " + d.file("quat.csv") + out,
                  "quat.csv:2: the quaternion", d.file("cell.toml"));
  check_cli_fails("identify --measurements " + d.file("target.csv") + out,
                  "target.csv:2: column 'target': must be a whole number", d.file("cell.toml"));
  check_cli_fails("identify --measurements " + d.file("config.csv") + out,
                  "config.csv:3: config 4 has other joint values than on line 2",
                  d.file("cell.toml"));
  write_text(d.file("ok.csv"), q + ",target,x,y,z\n0,10,0,20,0,-10,0,0,1,2,3\n");
  check_cli_fails(
      "identify --measurements " + d.file("ok.csv") + " --cell " + d.file("badcell.toml") + out,
      "badcell.toml:2: field 'state' = 'maybe'", d.file("cell.toml"));
  check_cli_fails(
      "identify --measurements " + d.file("ok.csv") + " --cell " + d.file("keycell.toml") + out,
      "unknown field 'offset'", d.file("cell.toml"));
  check_cli_fails("identify --measurements " + d.file("ok.csv") + " --length-unit ft" + out,
                  "--length-unit", d.file("cell.toml"));
  check_cli_fails("identify --measurements " + d.file("ok.csv") + " --out " + d.file("id.toml"),
                  "--cell-out", d.file("id.toml"));
  check_cli_fails("eval --measurements " + d.file("ok.csv") + " --out " + d.file("e.csv"), "--cell",
                  d.file("e.csv"));
}

TEST_CASE(
    "alcal calibrate --replay: a recorded log through the loop, the same bytes for 1 and 2 "
    "threads") {
  TempDir d("cli-replay");
  simulate(d, 80, 5, d.file("log.csv"));
  const std::string args = "calibrate --replay " + d.file("log.csv") +
                           " --method maxdet --pose-counts 10,20,40 --reps 2 --seed 3 --out ";
  for (const char* threads : {"1", "2"}) {
    const std::string tag = threads;
    const auto r =
        run_cli(args + d.file("r" + tag + ".csv"), std::string("OMP_NUM_THREADS=") + threads);
    REQUIRE_MESSAGE(r.status == 0, r.output);
    CHECK(r.output.find("maxdet replay of") != std::string::npos);
  }
  CHECK(read_text(d.file("r1.csv")) == read_text(d.file("r2.csv")));
  const auto rows = csv_rows(d.file("r1.csv"));
  REQUIRE(rows.size() == 7);  // the header, 2 repetitions × 3 batches
  CHECK(rows[0][0] == "method");
  CHECK(rows[3][3] == "40");   // poses after the last batch
  CHECK(rows[3][8] == "120");  // 40 test configurations × 3 reflectors
  CHECK(std::filesystem::exists(d.file("r1.timing.csv")));
  // The identified arm at 40 poses is far better than the nominal (a perturbed arm).
  CHECK(std::stod(rows[3][9]) < std::stod(rows[1][9]) + 1e-9);

  const std::string out = d.file("bad.csv");
  const std::string replay =
      "calibrate --replay " + d.file("log.csv") + " --pose-counts 10 --out " + out;
  check_cli_fails(replay + " --model-kind mlp", "--model-kind = mlp; a loop on target rows", out);
  check_cli_fails(replay + " --method mcd", "--method = mcd; model kind dh has no network", out);
  check_cli_fails(replay + " --method igs --model-kind hybrid", "--method = igs", out);
  check_cli_fails(replay + " --mode query", "--mode = query", out);
  check_cli_fails(replay + " --model-kind hybrid --harmonics 1",
                  "--harmonics is set; a hybrid on target rows", out);
  check_cli_fails(replay + " --max-poses 5", "--max-poses is set; a loop on target rows", out);
  check_cli_fails("calibrate --replay " + d.file("log.csv") + " --pose-counts 10,41 --out " + out,
                  "--pose-counts", out);
  check_cli_fails("calibrate --cell " + d.file("true_cell.toml") + " --out " + out,
                  "--cell is an option of --replay", out);
}

TEST_CASE("a grid's [[replay]] gives calibrate --replay's bytes per repetition") {
  TempDir d("cli-grid-replay");
  simulate(d, 60, 5, d.file("log.csv"));
  const std::string grid_text =
      "methods = [\"random\", \"maxdet\"]\nmodes = [\"pool\"]\nmodel_kinds = [\"dh\"]\n"
      "pose_counts = [10, 20]\nrepetitions = 2\nseed = 3\n[[replay]]\nname = \"arm\"\n"
      "measurements = \"log.csv\"\ntest_fraction = 0.4\n";
  write_text(d.file("g.toml"), grid_text);
  REQUIRE(run_cli("experiment --config " + d.file("g.toml") + " --out " + d.file("out")).status ==
          0);
  REQUIRE(run_cli("merge " + d.file("out")).status == 0);
  const auto targets = csv_rows(d.file("out/targets.csv"));
  REQUIRE(targets.size() == 9);  // the header, 2 methods × 2 repetitions × 2 batches
  CHECK(targets[0][10] == "mean_mm");
  CHECK(targets[1][19] == "arm");
  for (const char* method : {"random", "maxdet"}) {
    CAPTURE(method);
    const std::string out = d.file(std::string(method) + ".csv");
    REQUIRE(run_cli("calibrate --replay " + d.file("log.csv") + " --test-fraction 0.4 --method " +
                    method + " --pose-counts 10,20 --reps 2 --seed 3 --out " + out)
                .status == 0);
    const auto own = csv_rows(out);
    std::vector<std::string> from_grid, from_calibrate;
    for (const auto& row : targets)
      if (row[0] == method) from_grid.push_back(row[10] + " " + row[12] + " " + row[13]);
    for (std::size_t i = 1; i < own.size(); ++i)
      from_calibrate.push_back(own[i][9] + " " + own[i][11] + " " + own[i][12]);
    CHECK(from_grid.size() == 4);
    CHECK(from_grid == from_calibrate);  // mean, p95 and max target errors, to the byte
  }
  // Refused before any work: a pair the loop cannot run, a schedule the log's pool cannot
  // hold, a name of another source.
  auto refused = [&](const std::string& text, const std::string& why) {
    write_text(d.file("bad.toml"), text);
    const auto r = run_cli("experiment --config " + d.file("bad.toml") + " --out " + d.file("bad"));
    CAPTURE(r.output);
    CHECK(r.status != 0);
    CHECK(r.output.find(why) != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(d.file("bad/cells")));
  };
  std::string mlp = grid_text;
  mlp.replace(mlp.find("[\"dh\"]"), 6, "[\"mlp\"]");
  refused(mlp,
          "replay arm replays target points through a sensor cell; method random, model "
          "kind mlp, mode pool cannot run on it");
  std::string big = grid_text;
  big.replace(big.find("[10, 20]"), 8, "[10, 40]");
  refused(big, "more poses than the pool holds (36)");
  refused(grid_text + "[[replay]]\nname = \"arm\"\nmeasurements = \"log.csv\"\n",
          "replay 1: name 'arm' is another scenario's or replay's");
}

TEST_CASE("alcal identify --measurements --harmonics: joint errors beside the arm and the cell") {
  TempDir d("cli-measure-joint-errors");
  simulate(d, 80, 1, d.file("train.csv"));
  simulate(d, 60, 2, d.file("test.csv"));
  const std::string train = " --measurements " + d.file("train.csv") + " --harmonics 1";
  const auto id = run_cli("identify" + train + " --out " + d.file("id.toml") + " --cell-out " +
                          d.file("cell.toml"));
  REQUIRE_MESSAGE(id.status == 0, id.output);
  const std::string robot = read_text(d.file("id.toml"));
  CHECK(robot.find("[joint_errors]") != std::string::npos);
  CHECK(robot.find("harmonics = 1") != std::string::npos);
  const auto ev =
      run_cli("eval --robot " + d.file("id.toml") + " --cell " + d.file("cell.toml") +
              " --measurements " + d.file("test.csv") + " --out " + d.file("after.csv"));
  REQUIRE_MESSAGE(ev.status == 0, ev.output);
  CHECK(std::stod(csv_rows(d.file("after.csv"))[4][2]) < 0.05);  // a geometric arm: the noise
  // A URDF cannot hold them: the geometry is written, and what that costs is said.
  const auto urdf =
      run_cli("identify --robot " + alcal::test::data_path("icub_right_arm.urdf") + train +
              " --out " + d.file("id.urdf") + " --cell-out " + d.file("cell2.toml"));
  REQUIRE_MESSAGE(urdf.status == 0, urdf.output);
  CHECK(urdf.output.find("cannot hold the joint errors") != std::string::npos);
  CHECK(std::filesystem::exists(d.file("id.urdf")));
}

TEST_CASE("alcal train --hybrid --measurements: a URDF arm's correction from a tracker log") {
  TempDir d("cli-hybrid-measure");
  simulate(d, 80, 1, d.file("train.csv"));
  simulate(d, 60, 2, d.file("test.csv"));
  const std::string urdf = " --robot " + alcal::test::data_path("icub_right_arm.urdf");
  const auto id = run_cli("identify" + urdf + " --measurements " + d.file("train.csv") + " --out " +
                          d.file("id.urdf") + " --cell-out " + d.file("cell.toml"));
  REQUIRE_MESSAGE(id.status == 0, id.output);
  const std::string train = "train --hybrid " + d.file("id.urdf") + " --cell " +
                            d.file("cell.toml") + " --measurements " + d.file("train.csv") +
                            " --seed 3 --out ";
  const auto t = run_cli(train + d.file("h.alm"));
  REQUIRE_MESSAGE(t.status == 0, t.output);
  CHECK(t.output.find("on 80 samples") != std::string::npos);  // one flange pose a configuration
  const std::string test =
      " --cell " + d.file("cell.toml") + " --measurements " + d.file("test.csv");
  const auto arm =
      run_cli("eval --robot " + d.file("id.urdf") + test + " --out " + d.file("arm.csv"));
  const auto hybrid = run_cli("eval --robot " + d.file("id.urdf") + " --model " + d.file("h.alm") +
                              test + " --out " + d.file("hybrid.csv"));
  REQUIRE_MESSAGE(arm.status == 0, arm.output);
  REQUIRE_MESSAGE(hybrid.status == 0, hybrid.output);
  // A geometric arm: the identified URDF already fits to the noise, and the correction
  // network over it (a version-3 model file: URDF joints) must not spoil that.
  const double mean_arm = std::stod(csv_rows(d.file("arm.csv"))[4][2]);
  const double mean_hybrid = std::stod(csv_rows(d.file("hybrid.csv"))[4][2]);
  CAPTURE(mean_arm);
  CAPTURE(mean_hybrid);
  CHECK(mean_arm < 0.05);
  CHECK(mean_hybrid < 2 * mean_arm + 0.02);
  CHECK(read_text(d.file("h.alm")).substr(8, 1) == std::string(1, '\3'));

  check_cli_fails("train --measurements " + d.file("train.csv") + " --cell " + d.file("cell.toml") +
                      " --seed 1 --out " + d.file("x.alm"),
                  "--measurements trains a hybrid model: give --hybrid", d.file("x.alm"));
  check_cli_fails("train --hybrid " + d.file("id.urdf") + " --measurements " + d.file("train.csv") +
                      " --seed 1 --out " + d.file("x.alm"),
                  "--measurements needs --cell", d.file("x.alm"));
  check_cli_fails("train --seed 1 --out " + d.file("x.alm"),
                  "--labeled or --measurements is required", d.file("x.alm"));
}

TEST_CASE("alcal select --pool LOG: a recorded log's configurations as the pool, picked by id") {
  TempDir d("cli-select-log");
  simulate(d, 60, 4, d.file("log.csv"));
  simulate(d, 60, 4, d.file("again.csv"));  // the same configurations (same seed)
  for (const char* method : {"random", "gsx", "maxdet", "bait", "lcmd", "auto"}) {
    CAPTURE(method);
    const std::string args = std::string("select --pool ") + d.file("log.csv") + " --method " +
                             method + " --k 6 --seed 2 --out ";
    const auto r1 = run_cli(args + d.file("p1.csv"), "OMP_NUM_THREADS=1");
    const auto r2 = run_cli(args + d.file("p2.csv"), "OMP_NUM_THREADS=2");
    REQUIRE_MESSAGE(r1.status == 0, r1.output);
    REQUIRE(r2.status == 0);
    CHECK(read_text(d.file("p1.csv")) == read_text(d.file("p2.csv")));
    const auto picks = csv_rows(d.file("p1.csv"));
    REQUIRE(picks.size() == 7);
    CHECK(picks[0][0] == "config");
    std::set<std::string> ids;
    for (std::size_t i = 1; i < picks.size(); ++i) ids.insert(picks[i][0]);
    CHECK(ids.size() == 6);
  }
  // What is measured already is not picked again: the first 55 configurations measured
  // leave 5, and a batch of 5 takes exactly those.
  const auto rows = csv_rows(d.file("log.csv"));
  std::string first;
  for (std::size_t i = 0; i < 1 + 55 * 3; ++i) {
    for (std::size_t f = 0; f < rows[i].size(); ++f) first += (f ? "," : "") + rows[i][f];
    first += "\n";
  }
  write_text(d.file("measured.csv"), first);
  REQUIRE(run_cli("select --pool " + d.file("again.csv") + " --labeled " + d.file("measured.csv") +
                  " --method maxdet --k 5 --seed 2 --out " + d.file("rest.csv"))
              .status == 0);
  std::set<std::string> rest;
  for (const auto& r : csv_rows(d.file("rest.csv"))) rest.insert(r[0]);
  CHECK(rest == std::set<std::string>{"config", "55", "56", "57", "58", "59"});
  check_cli_fails("select --pool " + d.file("again.csv") + " --labeled " + d.file("log.csv") +
                      " --k 1 --seed 2 --out " + d.file("none.csv"),
                  "every configuration is measured", d.file("none.csv"));
  // The same log in metres picks the same with --length-unit m: auto's lack of fit reads
  // the measured rows' positions, and in metres taken for mm they would fit far too well.
  const std::size_t x =
      std::size_t(std::find(rows[0].begin(), rows[0].end(), "x") - rows[0].begin());
  const auto first_lines = [&](std::size_t lines, double scale) {
    std::string text;
    for (std::size_t i = 0; i < lines; ++i) {
      for (std::size_t f = 0; f < rows[i].size(); ++f) {
        const bool length = i > 0 && f >= x && f < x + 3;
        text += (f ? "," : "") +
                (length ? alcal::exact_number(std::stod(rows[i][f]) * scale) : rows[i][f]);
      }
      text += "\n";
    }
    return text;
  };
  write_text(d.file("twenty.csv"), first_lines(1 + 20 * 3, 1));
  write_text(d.file("twenty_m.csv"), first_lines(1 + 20 * 3, 1e-3));
  write_text(d.file("log_m.csv"), first_lines(rows.size(), 1e-3));
  const std::string pick = " --method auto --k 5 --seed 2 --out ";
  const auto mm = run_cli("select --pool " + d.file("log.csv") + " --labeled " +
                          d.file("twenty.csv") + pick + d.file("mm.csv"));
  REQUIRE(mm.status == 0);
  const auto m = run_cli("select --pool " + d.file("log_m.csv") + " --labeled " +
                         d.file("twenty_m.csv") + " --length-unit m" + pick + d.file("m.csv"));
  REQUIRE(m.status == 0);
  CHECK(read_text(d.file("mm.csv")) == read_text(d.file("m.csv")));
  CHECK(mm.output == m.output);  // the same regime and lack of fit
  const auto wrong = run_cli("select --pool " + d.file("log_m.csv") + " --labeled " +
                             d.file("twenty_m.csv") + pick + d.file("wrong.csv"));
  CHECK((wrong.status != 0 || wrong.output != mm.output));
  check_cli_fails(
      "select --pool " + d.file("log.csv") + " --length-unit ft" + pick + d.file("ft.csv"),
      "--length-unit", d.file("ft.csv"));
  check_cli_fails("select --length-unit m --mode query --k 1 --seed 1 --out " + d.file("q.csv"),
                  "--length-unit is for a measurement log", d.file("q.csv"));
}

TEST_CASE(
    "alcal calibrate --scenario with a cell: a simulated tracker on the UR5e, dh by default") {
  TempDir d("cli-scenario-cell");
  const std::string args = "calibrate --scenario " +
                           alcal::test::data_path("scenarios/ur5e_tracker.toml") +
                           " --method auto --pose-counts 20,40 --pool-size 2000 --seed 2 --out ";
  for (const char* threads : {"1", "2"}) {
    const std::string tag = threads;
    const auto r = run_cli(args + d.file("c" + tag + ".csv") + " --threads " + tag);
    REQUIRE_MESSAGE(r.status == 0, r.output);
    CHECK(r.output.find("through the simulated cell of scenario ur5e_tracker (3 target(s)), model "
                        "dh") != std::string::npos);
  }
  CHECK(read_text(d.file("c1.csv")) == read_text(d.file("c2.csv")));
  const auto rows = csv_rows(d.file("c1.csv"));
  REQUIRE(rows.size() == 3);
  CHECK(rows[1][16] == "prior");  // auto's first batch: nothing measured yet
  CHECK(rows[2][8] == "3000");    // 1000 noise-free test configurations × 3 reflectors
  // A tracker scenario's own flags: --cell and --test-fraction belong to --replay.
  check_cli_fails(args + d.file("bad.csv") + " --test-fraction 0.3", "--test-fraction is an option",
                  d.file("bad.csv"));
  write_text(d.file("sensorless.toml"), "[sensor]\nalong_mm = 0.01\n");
  check_cli_fails(
      "calibrate --scenario " + d.file("sensorless.toml") + " --out " + d.file("bad.csv"),
      "[sensor] describes the sensor of a 'cell'", d.file("bad.csv"));
}

TEST_CASE("the cell file's gravity in a sensor frame reads back; given otherwise it is an error") {
  const alcal::SensorCell cell = alcal::parse_sensor_cell(
      std::string("gravity_frame = \"sensor\"\ngravity = [0.1, 0, -9.8]\ngravity_station = 1\n") +
          kTrueCell,
      "g.toml");
  REQUIRE(cell.gravity_in_sensor.has_value());
  CHECK(*cell.gravity_in_sensor == Eigen::Vector3d(0.1, 0, -9.8));
  CHECK(cell.gravity_station == 1);
  const alcal::SensorCell again =
      alcal::parse_sensor_cell(alcal::format_sensor_cell(cell), "again.toml");
  CHECK(again.gravity_in_sensor == cell.gravity_in_sensor);
  CHECK(again.gravity_station == 1);
  // The default: a levelled sensor, z up.
  const alcal::SensorCell level =
      alcal::parse_sensor_cell(std::string("gravity_frame = \"sensor\"\n") + kTrueCell, "l.toml");
  CHECK(*level.gravity_in_sensor == Eigen::Vector3d(0, 0, -9.81));
  CHECK_FALSE(alcal::parse_sensor_cell(kTrueCell, "none.toml").gravity_in_sensor.has_value());
  CHECK_THROWS_WITH(alcal::parse_sensor_cell("gravity = [0, 0, -9.81]\n", "b.toml"),
                    doctest::Contains("b.toml:1: field 'gravity' needs gravity_frame"));
  CHECK_THROWS_WITH(alcal::parse_sensor_cell("gravity_frame = \"tracker\"\n", "f.toml"),
                    doctest::Contains("field 'gravity_frame' = 'tracker'"));
}

TEST_CASE("a station's beam noise model reads back from the cell file; a negative one is refused") {
  std::string text = kTrueCell;
  text.insert(text.find("[[target]]"),
              "noise_along_mm = 0.008\nnoise_along_mm_per_m = 0.0025\n"
              "noise_across_mm_per_m = 0.003\n");
  const alcal::SensorCell cell = alcal::parse_sensor_cell(text, "n.toml");
  CHECK(cell.stations[0].noise.along_mm == 0.008);
  CHECK(cell.stations[0].noise.across_mm_per_m == 0.003);
  const alcal::SensorCell again =
      alcal::parse_sensor_cell(alcal::format_sensor_cell(cell), "again.toml");
  CHECK(again.stations[0].noise == cell.stations[0].noise);
  CHECK_FALSE(alcal::parse_sensor_cell(kTrueCell, "none.toml").stations[0].noise.any());
  text.replace(text.find("0.003"), 5, "-0.003");
  CHECK_THROWS_WITH(alcal::parse_sensor_cell(text, "bad.toml"),
                    doctest::Contains("bad.toml:6: field 'noise_across_mm_per_m'"));
}

TEST_CASE("alcal sample --scenario with a cell: its tracker's rows, with its [sensor] noise") {
  TempDir d("cli-sample-cell");
  const std::string path = alcal::test::data_path("scenarios/ur5e_tracker.toml");
  const std::string args = "sample --scenario " + path + " --n 30 --seed 3 --label --out ";
  REQUIRE(run_cli(args + d.file("m.csv")).status == 0);
  REQUIRE(run_cli(args + d.file("exact.csv") + " --noise-free").status == 0);
  alcal::MeasurementReadOptions six;
  six.dof = 6;
  const alcal::MeasurementSet m = alcal::read_measurements(d.file("m.csv"), six).set;
  const alcal::MeasurementSet exact = alcal::read_measurements(d.file("exact.csv"), six).set;
  // The beam's σ grows with the range: no two rows alike, unlike --noise-pos.
  CHECK(m.size() > 0);
  CHECK(m.sigma_mm.maxCoeff() > 1.001 * m.sigma_mm.minCoeff());
  // Without noise, each row is where the scenario's true robot puts the target, seen from
  // its cell's station (the configurations in the order they were visited).
  const alcal::Scenario s = alcal::load_scenario(path);
  REQUIRE(s.cell.has_value());
  REQUIRE(exact.size() == 30 * Eigen::Index(s.cell->targets.size()));
  const alcal::TrueRobot truth = s.true_robot();
  Eigen::MatrixXd Q(exact.dof(), 30);
  for (Eigen::Index r = 0; r < exact.size(); ++r)
    Q.col(exact.config[std::size_t(r)]) = exact.Q.col(r);
  alcal::Rng unused(1);
  const Eigen::MatrixXd poses = alcal::measure_batch(truth, Q, {}, unused);
  const alcal::Pose sensor_from_base = s.cell->stations.front().base_from_sensor.inverse();
  double worst = 0;
  for (Eigen::Index r = 0; r < exact.size(); ++r) {
    const Eigen::Index n = exact.config[std::size_t(r)];
    alcal::Pose tip;
    tip.t = poses.col(n).head<3>();
    tip.R = alcal::rotation_from_quaternion(poses.col(n).tail<4>());
    const alcal::Target& t = *s.cell->target(exact.target[std::size_t(r)]);
    const Eigen::Vector3d expected = sensor_from_base.compose(tip.compose(t.offset)).t;
    worst = std::max(worst, (exact.Y.col(r).head<3>() - expected).norm());
  }
  CHECK(worst < 1e-6);
}
