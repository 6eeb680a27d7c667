#include <doctest/doctest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "alcal/core/isa.hpp"
#include "test_support.hpp"

using alcal::test::read_text;
using alcal::test::run_cli;
using alcal::test::TempDir;

TEST_CASE(
    "alcal train gives identical model bytes for 1 and 2 OpenMP threads and eval reports errors") {
  TempDir d("cli-train");
  REQUIRE(run_cli("sample --n 400 --seed 1 --label --out " + d.file("train.csv")).status == 0);
  REQUIRE(run_cli("sample --n 200 --seed 2 --label --out " + d.file("test.csv")).status == 0);
  const std::string args = "train --labeled " + d.file("train.csv") + " --epochs 5 --seed 3 --out ";
  REQUIRE(run_cli(args + d.file("m1.alm"), "OMP_NUM_THREADS=1").status == 0);
  REQUIRE(run_cli(args + d.file("m2.alm"), "OMP_NUM_THREADS=2").status == 0);
  CHECK(read_text(d.file("m1.alm")) == read_text(d.file("m2.alm")));
  // The training's own threads (--threads, TrainOptions::threads) do not change the bytes.
  const auto t2 = run_cli(args + d.file("t2.alm") + " --threads 2");
  CAPTURE(t2.output);
  REQUIRE(t2.status == 0);
  CHECK(read_text(d.file("m1.alm")) == read_text(d.file("t2.alm")));
  CHECK(run_cli(args + d.file("t0.alm") + " --threads 0").status != 0);
  CHECK_FALSE(std::filesystem::exists(d.file("t0.alm")));
  // Continue training from the model (calibration settings).
  REQUIRE(run_cli("train --labeled " + d.file("train.csv") + " --model " + d.file("m1.alm") +
                  " --epochs 2 --seed 4 --out " + d.file("m3.alm"))
              .status == 0);
  CHECK(read_text(d.file("m3.alm")) != read_text(d.file("m1.alm")));
  const auto e = run_cli("eval --model " + d.file("m3.alm") + " --test " + d.file("test.csv"));
  CHECK(e.status == 0);
  CHECK(e.output.find("samples,position_mm,angular_rad,geodesic_deg\n200,") != std::string::npos);
  const auto p1 = run_cli("predict --model " + d.file("m3.alm") + " --in " + d.file("test.csv") +
                          " --threads 1");
  const auto p2 = run_cli("predict --model " + d.file("m3.alm") + " --in " + d.file("test.csv") +
                          " --threads 2");
  CHECK(p1.status == 0);
  CHECK(p1.output == p2.output);
}

TEST_CASE("alcal train, predict and eval reject bad input without writing output") {
  TempDir d("cli-train-bad");
  REQUIRE(run_cli("sample --n 20 --seed 1 --out " + d.file("unlabeled.csv")).status == 0);
  REQUIRE(run_cli("sample --n 20 --seed 1 --label --out " + d.file("labeled.csv")).status == 0);
  alcal::test::write_text(d.file("trunc.alm"), "ALCALMLP\x01");
  const std::string out = d.file("m.alm");
  auto fails = [&](const std::string& args, const std::string& text) {
    alcal::test::check_cli_fails(args, text, out);
  };
  fails("train --labeled " + d.file("unlabeled.csv") + " --seed 1 --out " + out,
        "a labeled set needs the 14 columns");
  fails("train --labeled " + d.file("labeled.csv") + " --preset fancy --seed 1 --out " + out,
        "unknown preset 'fancy' (valid: thesis, thesis-as-reported, default)");
  fails("train --labeled " + d.file("labeled.csv") + " --model " + d.file("trunc.alm") +
            " --seed 1 --out " + out,
        "trunc.alm: truncated file");
  fails("train --labeled " + d.file("labeled.csv") + " --seed 1 --lr -1 --out " + out, "--lr");
  fails("predict --model " + d.file("trunc.alm") + " --in " + d.file("unlabeled.csv") + " --out " +
            out,
        "truncated file");
  fails("eval --model " + d.file("trunc.alm") + " --test " + d.file("labeled.csv"),
        "truncated file");
}

TEST_CASE("alcal --isa and ALCAL_ISA choose the kernels; avx2 and avx512 train the same bytes") {
  TempDir d("cli-isa");
  REQUIRE(run_cli("sample --n 300 --seed 1 --label --out " + d.file("train.csv")).status == 0);
  const std::string args = "train --labeled " + d.file("train.csv") + " --epochs 3 --seed 3 --out ";
  const auto version = run_cli("--version", "ALCAL_ISA=generic");
  CHECK(version.output.find("kernels: generic") != std::string::npos);
  // The option and the environment force the same variant (generic runs on any CPU).
  REQUIRE(run_cli("--isa generic " + args + d.file("option.alm")).status == 0);
  REQUIRE(run_cli(args + d.file("env.alm"), "ALCAL_ISA=generic").status == 0);
  CHECK(read_text(d.file("option.alm")) == read_text(d.file("env.alm")));
  // The vector variants this CPU runs give one set of bytes, generic another.
  const std::vector<alcal::Isa> supported = alcal::supported_isas();
  std::vector<std::string> vector_models;
  for (alcal::Isa isa : supported) {
    if (isa == alcal::Isa::Generic) continue;
    const std::string name = std::string(alcal::isa_name(isa));
    REQUIRE(run_cli(args + d.file(name + ".alm") + " --isa " + name).status == 0);
    vector_models.push_back(read_text(d.file(name + ".alm")));
    CHECK(vector_models.back() != read_text(d.file("env.alm")));
  }
  for (const auto& model : vector_models) CHECK(model == vector_models.front());
  const auto unknown = run_cli("--isa sse9 " + args + d.file("bad.alm"));
  CHECK(unknown.status != 0);
  CHECK(unknown.output.find("--isa") != std::string::npos);
  const auto bad_env = run_cli(args + d.file("bad.alm"), "ALCAL_ISA=sse9");
  CHECK(bad_env.status != 0);
  CHECK(bad_env.output.find("ALCAL_ISA = sse9: unknown instruction set") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(d.file("bad.alm")));
}
