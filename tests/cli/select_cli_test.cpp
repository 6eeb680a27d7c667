#include <doctest/doctest.h>

#include <filesystem>

#include "alcal/io/csv.hpp"
#include "test_support.hpp"

using alcal::test::read_text;
using alcal::test::run_cli;
using alcal::test::TempDir;

TEST_CASE("alcal select chooses batches with every method in pool and query mode, reproducibly") {
  TempDir d("cli-select");
  REQUIRE(run_cli("sample --n 500 --seed 5 --out " + d.file("pool.csv")).status == 0);
  REQUIRE(run_cli("sample --n 500 --seed 5 --label --out " + d.file("pool_labeled.csv")).status ==
          0);
  REQUIRE(run_cli("sample --n 60 --seed 6 --label --out " + d.file("T.csv")).status == 0);
  REQUIRE(run_cli("train --labeled " + d.file("T.csv") + " --epochs 2 --seed 1 --out " +
                  d.file("m.alm"))
              .status == 0);
  for (const char* method : {"random", "gsx", "igs", "mcd", "auto"})
    for (const char* mode : {"pool", "query"}) {
      CAPTURE(method);
      CAPTURE(mode);
      std::string args = std::string("select --method ") + method + " --mode " + mode +
                         " --k 4 --seed 2 --labeled " + d.file("T.csv") + " --model " +
                         d.file("m.alm") + " --evals 200";
      if (std::string(mode) == "pool") args += " --pool " + d.file("pool.csv");
      const auto a = run_cli(args + " --threads 1 --out " + d.file("a.csv"));
      REQUIRE(a.status == 0);
      REQUIRE(run_cli(args + " --threads 2 --out " + d.file("b.csv")).status == 0);
      CHECK(read_text(d.file("a.csv")) == read_text(d.file("b.csv")));
      const auto picks = alcal::read_csv(d.file("a.csv"));
      CHECK(picks.values.cols() == 4);
      CHECK((picks.header[0] == "index") == (std::string(mode) == "pool"));
      CHECK((picks.header.back() == "qz") == (std::string(method) == "igs"));
      // auto names its regime: T's poses are the nominal robot's own, without noise.
      CHECK((a.output.find("select: auto chose the batch in the parametric regime") !=
             std::string::npos) == (std::string(method) == "auto"));
    }
  // A table labeler for iGS: the measured poses of the pool rows.
  REQUIRE(run_cli("select --method igs --k 3 --seed 2 --pool " + d.file("pool.csv") + " --labels " +
                  d.file("pool_labeled.csv") + " --model " + d.file("m.alm") + " --out " +
                  d.file("t.csv"))
              .status == 0);
}

TEST_CASE("alcal select rejects bad requests with a message and no output file") {
  TempDir d("cli-select-bad");
  REQUIRE(run_cli("sample --n 50 --seed 5 --out " + d.file("pool.csv")).status == 0);
  REQUIRE(run_cli("sample --n 40 --seed 7 --label --out " + d.file("other_labels.csv")).status ==
          0);
  const std::string out = d.file("picks.csv");
  auto fails = [&](const std::string& args, const std::string& text) {
    alcal::test::check_cli_fails(args + " --out " + out, text, out);
  };
  const std::string pool = " --pool " + d.file("pool.csv");
  fails("select --method gsx --k 51 --seed 1" + pool,
        "batch size k = 51 is larger than the pool (50 points available)");
  fails("select --method mcd --k 5 --seed 1" + pool, "mcd needs a model (--model)");
  fails("select --method best --k 5 --seed 1" + pool, "unknown method 'best'");
  fails("select --method gsx --mode swap --k 5 --seed 1" + pool, "--mode: unknown value 'swap'");
  fails("select --method gsx --k 5 --seed 1", "--mode pool needs --pool");
  fails("select --method gsx --mode query --k 5 --seed 1 --optimizer simplex",
        "--optimizer: unknown value 'simplex'");
  fails("select --method gsx --k 5 --seed 1 --labels " + d.file("other_labels.csv") + pool,
        "does not match the pool");
}
