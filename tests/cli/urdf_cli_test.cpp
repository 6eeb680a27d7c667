// The CLI on URDF robots: --robot arm.urdf --base LINK --tip LINK.
#include <doctest/doctest.h>

#include "alcal/io/csv.hpp"
#include "alcal/io/urdf_robot.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "test_support.hpp"

using alcal::test::check_cli_fails;
using alcal::test::run_cli;
using alcal::test::TempDir;

namespace {
const std::string kPanda = alcal::test::data_path("franka_panda.urdf");
const std::string kChain = " --robot " + kPanda + " --base panda_link0 --tip panda_hand_tcp";
}  // namespace

TEST_CASE("alcal on a URDF robot: perturb, sample, identify --out URDF, fk of the written file") {
  TempDir d("cli-urdf");
  REQUIRE(run_cli("perturb" + kChain +
                  " --seed 5 --sigma-a 1 --sigma-d 1 --sigma-alpha 0.5 --sigma-offset 0.5 --out " +
                  d.file("true.urdf"))
              .status == 0);
  REQUIRE(run_cli("sample" + kChain + " --n 120 --seed 1 --label --true-robot " +
                  d.file("true.urdf") + " --out " + d.file("m.csv"))
              .status == 0);
  const auto r = run_cli("identify" + kChain + " --labeled " + d.file("m.csv") + " --out " +
                         d.file("id.urdf"));
  REQUIRE(r.status == 0);
  CHECK(r.output.find(
            "identified 34 of 55 joint origin and offset parameters (rank) from 120 poses") !=
        std::string::npos);

  // The written robot is a URDF file whose FK (through the CLI) is the true robot's.
  REQUIRE(run_cli("sample" + kChain + " --n 200 --seed 2 --out " + d.file("q.csv")).status == 0);
  for (const char* robot : {"true", "id"})
    REQUIRE(run_cli(std::string("fk --robot ") + d.file(std::string(robot) + ".urdf") +
                    " --base panda_link0 --tip panda_hand_tcp --in " + d.file("q.csv") + " --out " +
                    d.file(std::string(robot) + ".csv"))
                .status == 0);
  const auto truth = alcal::read_csv(d.file("true.csv")),
             identified = alcal::read_csv(d.file("id.csv"));
  CHECK((truth.values - identified.values).cwiseAbs().maxCoeff() < 1e-6);
  // The library reads the files the CLI wrote and agrees with the CLI's FK.
  const alcal::UrdfRobot id =
      alcal::load_urdf(d.file("id.urdf"), {"panda_link0", "panda_hand_tcp"});
  const alcal::Dataset q = alcal::read_dataset(d.file("q.csv"), id.chain);
  CHECK((id.chain.forward_batch(q.Q) - alcal::read_dataset(d.file("id.csv"), id.chain).Y)
            .cwiseAbs()
            .maxCoeff() < 1e-9);
}

TEST_CASE("alcal train and calibrate take a URDF robot") {
  TempDir d("cli-urdf-calib");
  REQUIRE(run_cli("sample" + kChain + " --n 60 --seed 1 --label --out " + d.file("m.csv")).status ==
          0);
  REQUIRE(run_cli("train" + kChain + " --labeled " + d.file("m.csv") +
                  " --epochs 2 --seed 3 --out " + d.file("m.alm"))
              .status == 0);
  REQUIRE(run_cli("perturb" + kChain +
                  " --seed 5 --sigma-a 1 --sigma-d 1 --sigma-alpha 0.5 --sigma-offset 0.5 --out " +
                  d.file("true.urdf"))
              .status == 0);
  for (const char* kind : {"dh", "hybrid"}) {
    CAPTURE(kind);
    const auto r = run_cli(
        "calibrate" + kChain + " --true-robot " + d.file("true.urdf") + " --model-kind " + kind +
        " --method random --pose-counts 10,30 --pool-size 300 --pretrain-samples 200"
        " --pretrain-epochs 1 --train-steps 50 --train-epochs 1 --out " +
        d.file(std::string(kind) + ".csv"));
    CAPTURE(r.output);
    CHECK(r.status == 0);
  }
}

TEST_CASE("alcal rejects bad URDF robot options with the file and link named, no output") {
  TempDir d("cli-urdf-bad");
  const std::string out = d.file("q.csv");
  check_cli_fails(
      "sample --robot " + kPanda + " --base panda_link0 --tip nowhere --n 5 --seed 1 --out " + out,
      "franka_panda.urdf: tip link 'nowhere' is not a <link> of the file", out);
  check_cli_fails("sample --robot " + kPanda + " --n 5 --seed 1 --out " + out,
                  "no tip link given and base link 'panda_link0' has 3 leaf links", out);
  check_cli_fails("sample --tip panda_hand --n 5 --seed 1 --out " + out,
                  "--base and --tip choose the chain of a URDF", out);
  check_cli_fails("sample --robot " + kPanda +
                      " --base panda_link0 --tip panda_leftfinger --n 5 --seed 1 --out " + out,
                  "'panda_finger_joint1' is prismatic", out);
  check_cli_fails("perturb" + kChain + " --seed 1 --sigma-a 1 --out " + d.file("t.toml"),
                  "write it as URDF", d.file("t.toml"));
}
