// maxdet and bait from the command line: alcal select, alcal calibrate, grids.
#include <doctest/doctest.h>

#include <filesystem>

#include "alcal/io/csv.hpp"
#include "alcal/io/experiment.hpp"
#include "test_support.hpp"

using alcal::test::check_cli_fails;
using alcal::test::read_text;
using alcal::test::run_cli;
using alcal::test::TempDir;

TEST_CASE(
    "alcal select runs maxdet and bait in pool and query mode, the same for 1 and 2 threads") {
  TempDir d("cli-design");
  REQUIRE(run_cli("sample --n 400 --seed 5 --out " + d.file("pool.csv")).status == 0);
  REQUIRE(run_cli("sample --n 20 --seed 6 --label --out " + d.file("T.csv")).status == 0);
  for (const char* method : {"maxdet", "bait"})
    for (const char* mode : {"pool", "query"}) {
      CAPTURE(method);
      CAPTURE(mode);
      std::string args = std::string("select --method ") + method + " --mode " + mode +
                         " --k 5 --seed 2 --labeled " + d.file("T.csv") +
                         " --evals 300 --features jacobian --noise-pos 0.1 --noise-rot 0.05";
      if (std::string(mode) == "pool") args += " --pool " + d.file("pool.csv");
      REQUIRE(run_cli(args + " --threads 1 --out " + d.file("a.csv")).status == 0);
      REQUIRE(run_cli(args + " --threads 2 --out " + d.file("b.csv")).status == 0);
      CHECK(read_text(d.file("a.csv")) == read_text(d.file("b.csv")));
      CHECK(alcal::read_csv(d.file("a.csv")).values.cols() == 5);
    }
}

TEST_CASE("design selector options that cannot work give errors naming the option, and no output") {
  TempDir d("cli-design-bad");
  REQUIRE(run_cli("sample --n 50 --seed 5 --out " + d.file("pool.csv")).status == 0);
  const std::string pool = " --pool " + d.file("pool.csv"), out = d.file("o.csv");
  check_cli_fails(
      "select --method maxdet --k 3 --seed 1 --features gradient" + pool + " --out " + out,
      "--features: unknown feature map 'gradient' (valid: auto, jacobian, grad, last, combined)",
      out);
  check_cli_fails("select --method gsx --k 3 --seed 1 --features jacobian" + pool + " --out " + out,
                  "--features = jacobian; only maxdet, bait, lcmd use features", out);
  check_cli_fails("select --method bait --k 3 --seed 1 --ridge 0" + pool + " --out " + out,
                  "--ridge = 0.000000; must be > 0", out);
  const std::string scenario = alcal::test::data_path("scenarios/geometric.toml");
  check_cli_fails("calibrate --scenario " + scenario +
                      " --model-kind mlp --method bait --features jacobian --out " + out,
                  "--features = jacobian; model kind mlp has no DH model to linearize", out);
  check_cli_fails("calibrate --scenario " + scenario +
                      " --model-kind dh --method lcmd --features grad --out " + out,
                  "--features = grad; model kind dh has no network", out);
  check_cli_fails("calibrate --scenario " + scenario +
                      " --model-kind mlp --method maxdet --sketch-dim 0 --out " + out,
                  "--sketch-dim = 0; must be >= 1", out);
  check_cli_fails(
      "calibrate --scenario " + scenario + " --model-kind dh --method lcmd --exchange --out " + out,
      "--exchange = true; lcmd has no exchange pass", out);
  check_cli_fails("select --method lcmd --k 3 --seed 1 --exchange" + pool + " --out " + out,
                  "--exchange = true; lcmd has no exchange pass", out);
  check_cli_fails("select --method maxdet --k 3 --seed 1 --sketch-dim 0" + pool + " --out " + out,
                  "--sketch-dim = 0; must be >= 1", out);
  check_cli_fails("select --method maxdet --k 3 --seed 1 --features grad" + pool + " --out " + out,
                  "--features grad needs the network: --model", out);
  check_cli_fails(
      "calibrate --scenario " + scenario + " --model-kind dh --method bait --ridge -1 --out " + out,
      "--ridge = -1.000000; must be > 0", out);
  const std::string grid = d.file("g.toml");
  alcal::test::write_text(
      grid,
      "methods = [\"maxdet\"]\nmodes = [\"pool\"]\npools = [100]\npose_counts = [10]\n"
      "features = \"gradient\"\n");
  check_cli_fails("experiment --config " + grid + " --out " + d.file("e"),
                  "field 'features': unknown feature map 'gradient'", d.file("e/grid.toml"));
  alcal::test::write_text(
      grid,
      "methods = [\"maxdet\"]\nmodes = [\"pool\"]\npools = [100]\npose_counts = "
      "[10]\nsketch_dim = 0\n");
  check_cli_fails("experiment --config " + grid + " --out " + d.file("e"), "sketch_dim",
                  d.file("e/grid.toml"));
}

TEST_CASE(
    "alcal calibrate with model kind dh writes the linearized prediction beside the measured "
    "error") {
  TempDir d("cli-design-calib");
  const std::string scenario = alcal::test::data_path("scenarios/geometric.toml"),
                    out = d.file("r.csv");
  const auto r = run_cli("calibrate --scenario " + scenario +
                         " --model-kind dh --method maxdet --pose-counts 15,30 "
                         "--pool-size 500 --reps 2 --out " +
                         out);
  REQUIRE(r.status == 0);
  const auto t = alcal::read_csv(d.file("r.linearized.csv"));
  REQUIRE(t.header == std::vector<std::string>{"rep", "iteration", "n_train", "position_mm",
                                               "predicted_mm", "predicted_rms_mm"});
  REQUIRE(t.values.cols() == 4);  // 2 repetitions x 2 iterations
  for (Eigen::Index c = 0; c < 4; ++c) {
    CHECK(t.values(3, c) == doctest::Approx(t.values(4, c)).epsilon(0.5));  // measured vs predicted
    CHECK(t.values(4, c) < t.values(5, c));  // the mean norm is below the rms
  }
  // The grid runs a design selector where the model kind has its features: with auto,
  // maxdet and bait skip the plain MLP (as before grad features), lcmd does not.
  alcal::ExperimentGrid g;
  g.methods = {alcal::Method::Random, alcal::Method::MaxDet, alcal::Method::Bait,
               alcal::Method::Lcmd};
  g.modes = {alcal::SelectionMode::Pool};
  g.pools = {100};
  g.batches = {{10, 1}};
  g.model_kinds = {alcal::ModelKind::Mlp, alcal::ModelKind::Hybrid, alcal::ModelKind::Dh};
  auto ids = [&] {
    std::vector<std::string> out;
    for (const auto& c : alcal::grid_cells(g))
      out.push_back(to_string(c.model) + ":" + to_string(c.method));
    return out;
  };
  CHECK(ids() == std::vector<std::string>{"mlp:random", "mlp:lcmd", "hybrid:random",
                                          "hybrid:maxdet", "hybrid:bait", "hybrid:lcmd",
                                          "dh:random", "dh:maxdet", "dh:bait", "dh:lcmd"});
  g.base.config.selection.design.features = alcal::FeatureMap::Grad;
  CHECK(ids() == std::vector<std::string>{"mlp:random", "mlp:maxdet", "mlp:bait", "mlp:lcmd",
                                          "hybrid:random", "hybrid:maxdet", "hybrid:bait",
                                          "hybrid:lcmd", "dh:random"});
  g.base.config.selection.design.features = alcal::FeatureMap::Combined;
  CHECK(ids() == std::vector<std::string>{"mlp:random", "hybrid:random", "hybrid:maxdet",
                                          "hybrid:bait", "hybrid:lcmd", "dh:random"});
  // Each pair left out is named, with why; auto runs with every model kind.
  const auto skipped = alcal::grid_skips(g);
  REQUIRE(skipped.size() == 6);  // mlp: maxdet, bait, lcmd; dh: maxdet, bait, lcmd
  CHECK(skipped[0] ==
        "maxdet with model kind mlp: model kind mlp has no DH model for combined "
        "features");
  CHECK(skipped[5] ==
        "lcmd with model kind dh: model kind dh has no network for combined features");
  g.base.config.selection.design.features = alcal::FeatureMap::Auto;
  g.methods = {alcal::Method::Auto, alcal::Method::Mcd};
  CHECK(ids() ==
        std::vector<std::string>{"mlp:auto", "mlp:mcd", "hybrid:auto", "hybrid:mcd", "dh:auto"});
  CHECK(alcal::grid_skips(g) ==
        std::vector<std::string>{
            "mcd with model kind dh: model kind dh has no network to predict with or drop out of"});
  const std::string md = alcal::summary_markdown({}, "g", 5, 5, alcal::grid_skips(g));
  CHECK(md.find("Not run (the grid asks for them, the model kind cannot run them):\n- mcd with "
                "model kind dh") != std::string::npos);
}

TEST_CASE(
    "calibrate --method auto: maxdet once the poses fit the geometric arm, herding on the "
    "compliant one; each batch's regime in <out>.design.csv, the same for 1 and 2 threads") {
  TempDir d("auto");
  auto regimes = [&](const std::string& scenario, const std::string& threads) {
    const std::string out = d.file(scenario + threads + ".csv");
    const auto r = run_cli("calibrate --scenario " +
                           alcal::test::data_path("scenarios/" + scenario + ".toml") +
                           " --model-kind dh --method auto --pose-counts 25,60 --reps 1 --seed 3"
                           " --threads " +
                           threads + " --out " + out);
    REQUIRE_MESSAGE(r.status == 0, r.output);
    CHECK(r.output.find("design regime") != std::string::npos);
    return read_text(d.file(scenario + threads + ".design.csv"));
  };
  const std::string geometric = regimes("geometric", "1");
  const std::string compliant = regimes("compliant", "1");
  CHECK(geometric.rfind("rep,iteration,n_train,regime,lack_of_fit_position,", 0) == 0);
  CHECK(geometric.find("0,1,25,prior,nan,nan") != std::string::npos);
  CHECK(geometric.find("0,2,60,parametric,") != std::string::npos);
  CHECK(compliant.find("0,2,60,robust,") != std::string::npos);
  CHECK(regimes("compliant", "2") == compliant);
  CHECK(read_text(d.file("compliant2.csv")) == read_text(d.file("compliant1.csv")));
  // The parametric batches are maxdet's, whose gain scans run on the threads.
  CHECK(regimes("geometric", "2") == geometric);
  CHECK(read_text(d.file("geometric2.csv")) == read_text(d.file("geometric1.csv")));
}
