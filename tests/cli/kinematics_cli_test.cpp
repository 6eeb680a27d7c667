#include <doctest/doctest.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "alcal/calib/metrics.hpp"
#include "alcal/core/units.hpp"
#include "alcal/io/csv.hpp"
#include "alcal/io/exact_number.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/io/scenario_file.hpp"
#include "alcal/kinematics/joint_errors.hpp"
#include "test_support.hpp"

using alcal::test::run_cli;
using alcal::test::TempDir;

using alcal::test::check_cli_fails;

TEST_CASE("alcal sample and fk agree, and the same seed gives the same bytes") {
  TempDir d("cli-fk");
  REQUIRE(run_cli("sample --n 50 --seed 3 --label --out " + d.file("a.csv")).status == 0);
  REQUIRE(run_cli("sample --n 50 --seed 3 --label --out " + d.file("b.csv")).status == 0);
  CHECK(alcal::test::read_text(d.file("a.csv")) == alcal::test::read_text(d.file("b.csv")));
  REQUIRE(run_cli("sample --n 50 --seed 3 --out " + d.file("q.csv")).status == 0);
  REQUIRE(run_cli("fk --in " + d.file("q.csv") + " --out " + d.file("p.csv")).status == 0);
  // The file holds degrees: deg → rad → deg may move the last bit, hence a tolerance.
  const auto fk = alcal::read_csv(d.file("p.csv")), sampled = alcal::read_csv(d.file("a.csv"));
  CHECK(fk.header == sampled.header);
  CHECK((fk.values - sampled.values).cwiseAbs().maxCoeff() < 1e-9);
  const auto r = run_cli("fk --in " + d.file("q.csv"));
  CHECK(r.status == 0);
  CHECK(r.output == alcal::test::read_text(d.file("p.csv")));
}

TEST_CASE("alcal CLI rejects bad input with a message, non-zero exit and no output file") {
  TempDir d("cli-bad");
  const std::string out = d.file("out.csv");
  alcal::test::write_text(d.file("nan.csv"), "q0,q1,q2,q3,q4,q5,q6\n0,10,0,nan,0,-10,0\n");
  alcal::test::write_text(d.file("short.csv"), "q0,q1,q2,q3,q4,q5,q6\n0,10,0\n");
  alcal::test::write_text(d.file("limits.csv"), "q0,q1,q2,q3,q4,q5,q6\n0,10,0,20,0,-10,50\n");
  alcal::test::write_text(d.file("empty.csv"), "");
  alcal::test::write_text(d.file("noheader.csv"), "0,10,0,20,0,-10,0\n");
  alcal::test::write_text(d.file("bad.toml"), "[[link]]\na = 1\n");
  check_cli_fails("fk --in " + d.file("nan.csv") + " --out " + out,
                  "nan.csv:2:4: column 'q3': not a finite number", out);
  check_cli_fails("fk --in " + d.file("short.csv") + " --out " + out,
                  "short.csv:2: expected 7 columns, found 3", out);
  check_cli_fails("fk --in " + d.file("limits.csv") + " --out " + out,
                  "limits.csv:2:7: column 'q6': angle 50 deg outside", out);
  check_cli_fails("fk --in " + d.file("empty.csv") + " --out " + out, "empty.csv: empty file", out);
  check_cli_fails("fk --in " + d.file("noheader.csv") + " --out " + out,
                  "noheader.csv:1:1: missing header row", out);
  check_cli_fails(
      "fk --robot " + d.file("bad.toml") + " --in " + d.file("nan.csv") + " --out " + out,
      "bad.toml:1: link 0: missing field 'd'", out);
  check_cli_fails("fk --in " + d.file("missing.csv") + " --out " + out, "--in: File does not exist",
                  out);
  check_cli_fails("sample --n 10 --seed 1 --bogus --out " + out, "--bogus", out);
  check_cli_fails("sample --n -5 --seed 1 --out " + out, "--n", out);
  check_cli_fails("sample --n 5 --seed 1 --noise-pos 1 --out " + out, "need --label", out);
  check_cli_fails("perturb --seed 1 --sigma-a -1 --out " + out, "--sigma-a", out);
  check_cli_fails("sample --n 5 --seed 1 --out /nonexistent-dir/x.csv",
                  "/nonexistent-dir/x.csv: cannot create", out);
  CHECK(run_cli("fk --in " + d.file("limits.csv") + " --clamp --out " + out).status == 0);
  CHECK(std::filesystem::exists(out));
}

TEST_CASE("every subcommand has --help") {
  for (const char* c : {"fk", "sample", "perturb"}) {
    const auto r = run_cli(std::string(c) + " --help");
    CHECK(r.status == 0);
    CHECK(r.output.find("--out") != std::string::npos);
  }
}

TEST_CASE("alcal perturb writes a robot that sample --true-robot uses") {
  TempDir d("cli-perturb");
  REQUIRE(run_cli("perturb --seed 4 --sigma-a 1 --sigma-offset 0.5 --out " + d.file("true.toml"))
              .status == 0);
  REQUIRE(run_cli("sample --n 5 --seed 1 --label --true-robot " + d.file("true.toml") + " --out " +
                  d.file("t.csv"))
              .status == 0);
  REQUIRE(run_cli("sample --n 5 --seed 1 --label --out " + d.file("n.csv")).status == 0);
  CHECK(alcal::test::read_text(d.file("t.csv")) != alcal::test::read_text(d.file("n.csv")));
}

TEST_CASE("alcal identify recovers a perturbed robot and train --hybrid builds on it") {
  TempDir d("cli-identify");
  REQUIRE(
      run_cli(
          "perturb --seed 5 --sigma-a 1 --sigma-d 1 --sigma-alpha 0.5 --sigma-offset 0.5 --out " +
          d.file("t.toml"))
          .status == 0);
  REQUIRE(run_cli("sample --n 80 --seed 1 --label --true-robot " + d.file("t.toml") + " --out " +
                  d.file("m.csv"))
              .status == 0);
  const auto r = run_cli("identify --labeled " + d.file("m.csv") + " --out " + d.file("id.toml"));
  REQUIRE(r.status == 0);
  CHECK(r.output.find("identified 32 of 40 DH parameters (rank) from 80 poses") !=
        std::string::npos);
  // On fresh configurations the identified robot's poses are the true robot's.
  REQUIRE(run_cli("sample --n 200 --seed 2 --out " + d.file("q.csv")).status == 0);
  REQUIRE(run_cli("fk --robot " + d.file("t.toml") + " --in " + d.file("q.csv") + " --out " +
                  d.file("true.csv"))
              .status == 0);
  REQUIRE(run_cli("fk --robot " + d.file("id.toml") + " --in " + d.file("q.csv") + " --out " +
                  d.file("id.csv"))
              .status == 0);
  const auto truth = alcal::read_csv(d.file("true.csv")),
             identified = alcal::read_csv(d.file("id.csv"));
  CHECK((truth.values - identified.values).cwiseAbs().maxCoeff() < 1e-6);
  // A hybrid model on the identified robot: nothing left to correct, so it stays accurate.
  REQUIRE(run_cli("train --labeled " + d.file("m.csv") + " --hybrid " + d.file("id.toml") +
                  " --epochs 20 --seed 3 --out " + d.file("h.alm"))
              .status == 0);
  const auto e = run_cli("eval --model " + d.file("h.alm") + " --test " + d.file("true.csv"));
  REQUIRE(e.status == 0);
  const double position = std::stod(e.output.substr(e.output.find("\n200,") + 5));
  CHECK(position < 0.05);
  check_cli_fails("train --labeled " + d.file("m.csv") + " --hybrid " + d.file("id.toml") +
                      " --model " + d.file("h.alm") + " --seed 1 --out " + d.file("x.alm"),
                  "--model excludes --hybrid", d.file("x.alm"));
  check_cli_fails("identify --labeled " + d.file("q.csv") + " --out " + d.file("x.toml"), "q.csv",
                  d.file("x.toml"));
}

TEST_CASE("alcal sample --scenario labels with the scenario's true robot and noise") {
  TempDir d("cli-sample-scenario");
  const std::string scenario = alcal::test::data_path("scenarios/compliant.toml");
  REQUIRE(run_cli("sample --n 150 --seed 4 --label --scenario " + scenario + " --out " +
                  d.file("a.csv"))
              .status == 0);
  REQUIRE(run_cli("sample --n 150 --seed 4 --label --scenario " + scenario + " --out " +
                  d.file("b.csv"))
              .status == 0);
  CHECK(alcal::test::read_text(d.file("a.csv")) == alcal::test::read_text(d.file("b.csv")));
  // The nominal robot is centimetres off; DH identification leaves the compliance and
  // encoder errors (well above the 0.1 mm noise).
  REQUIRE(run_cli("sample --n 150 --seed 4 --label --out " + d.file("nominal.csv")).status == 0);
  const auto a = alcal::read_csv(d.file("a.csv")), nominal = alcal::read_csv(d.file("nominal.csv"));
  CHECK((a.values.topRows(7) - nominal.values.topRows(7)).cwiseAbs().maxCoeff() <
        1e-9);  // same configurations
  CHECK((a.values.middleRows(7, 3) - nominal.values.middleRows(7, 3)).colwise().norm().mean() >
        5.0);
  const auto r = run_cli("identify --labeled " + d.file("a.csv") + " --out " + d.file("id.toml"));
  REQUIRE(r.status == 0);
  const auto after = r.output.find("after");
  REQUIRE(after != std::string::npos);
  const double residual = std::stod(r.output.substr(r.output.rfind(", ", after) + 2));
  CHECK(residual > 0.3);
  check_cli_fails("sample --n 5 --seed 1 --scenario " + scenario + " --out " + d.file("x.csv"),
                  "need --label", d.file("x.csv"));
  check_cli_fails("sample --n 5 --seed 1 --label --scenario " + scenario + " --noise-pos 1 --out " +
                      d.file("x.csv"),
                  "--noise-pos excludes --scenario", d.file("x.csv"));
}

TEST_CASE(
    "alcal sample --in measures given configurations, --noise-free exactly, and eval scores a "
    "robot's kinematics") {
  TempDir d("cli-sample-in");
  const std::string scenario = alcal::test::data_path("scenarios/compliant.toml");
  REQUIRE(run_cli("sample --n 60 --seed 5 --out " + d.file("q.csv")).status == 0);
  REQUIRE(run_cli("sample --in " + d.file("q.csv") + " --seed 1 --label --scenario " + scenario +
                  " --out " + d.file("noisy.csv"))
              .status == 0);
  REQUIRE(run_cli("sample --in " + d.file("q.csv") + " --seed 1 --label --noise-free --scenario " +
                  scenario + " --out " + d.file("exact.csv"))
              .status == 0);
  const alcal::Scenario s = alcal::load_scenario(scenario);
  const auto q = alcal::read_dataset(d.file("q.csv"), s.nominal);
  const auto exact = alcal::read_dataset(d.file("exact.csv"), s.nominal),
             noisy = alcal::read_dataset(d.file("noisy.csv"), s.nominal);
  CHECK((exact.Q - q.Q).cwiseAbs().maxCoeff() < 1e-12);  // the given configurations, in their order
  CHECK((exact.Y - s.true_robot().poses(q.Q)).cwiseAbs().maxCoeff() < 1e-9);
  const double noise_mm = (noisy.Y.topRows(3) - exact.Y.topRows(3)).colwise().norm().mean();
  CHECK(noise_mm > 0.05);  // 0.1 mm per axis: about 0.16 mm
  CHECK(noise_mm < 0.4);

  // Without --model, eval scores --robot's forward kinematics (here the nominal robot's).
  const auto r = run_cli("eval --test " + d.file("exact.csv"));
  REQUIRE(r.status == 0);
  const alcal::PoseErrors want = alcal::pose_errors(s.nominal.forward_batch(q.Q), exact.Y);
  const auto row = r.output.substr(r.output.find('\n') + 1);
  CHECK(std::stod(row.substr(row.find(',') + 1)) ==
        doctest::Approx(want.position_mm).epsilon(1e-5));
  CHECK(want.position_mm > 5.0);

  check_cli_fails("sample --seed 1 --out " + d.file("x.csv"), "--n or --in", d.file("x.csv"));
  check_cli_fails("sample --n 5 --in " + d.file("q.csv") + " --seed 1 --out " + d.file("x.csv"),
                  "excludes", d.file("x.csv"));
  check_cli_fails("sample --n 5 --seed 1 --label --noise-free --out " + d.file("x.csv"),
                  "--noise-free needs --scenario", d.file("x.csv"));
}

TEST_CASE(
    "alcal identify --compliance --harmonics explains a compliant arm and fk applies the file" *
    doctest::test_suite("slow")) {
  TempDir d("cli-joint-errors");
  const std::string scenario = alcal::test::data_path("scenarios/compliant.toml");
  REQUIRE(run_cli("sample --n 150 --seed 4 --label --scenario " + scenario + " --out " +
                  d.file("a.csv"))
              .status == 0);
  const auto r = run_cli("identify --labeled " + d.file("a.csv") +
                         " --compliance lumped --harmonics 3 --out " + d.file("je.toml"));
  REQUIRE(r.status == 0);
  CHECK(r.output.find("DH and joint error parameters") != std::string::npos);
  // The first joint of the iCub is horizontal: its first link's torque is a first harmonic
  // of its angle, which the transmission terms also hold (kinematics/joint_errors_test.cpp).
  REQUIRE(r.output.find("unidentifiable direction 1: ") != std::string::npos);
  bool mixed = false;
  std::istringstream lines(r.output);
  for (std::string line; std::getline(lines, line);)
    mixed =
        mixed ||
        (line.find("unidentifiable direction") != std::string::npos &&
         line.find("j0 link") != std::string::npos &&
         (line.find("j0 sin") != std::string::npos || line.find("j0 cos") != std::string::npos));
  CHECK(mixed);
  const auto after = r.output.find("after");
  REQUIRE(after != std::string::npos);
  // DH parameters alone leave more than 0.3 mm here (the case above); with the joint
  // errors what is left is about the 0.1 mm-per-axis noise.
  const double residual = std::stod(r.output.substr(r.output.rfind(", ", after) + 2));
  CHECK(residual < 0.2);
  CHECK(alcal::test::read_text(d.file("je.toml")).find("[joint_errors]") != std::string::npos);
  // fk reads the joint errors back from the file: its poses are the identified model's.
  const auto labeled = alcal::read_csv(d.file("a.csv"));
  alcal::test::write_text(
      d.file("q.csv"),
      alcal::format_csv({"q0", "q1", "q2", "q3", "q4", "q5", "q6"}, labeled.values.topRows(7)));
  REQUIRE(run_cli("fk --robot " + d.file("je.toml") + " --in " + d.file("q.csv") + " --out " +
                  d.file("p.csv"))
              .status == 0);
  const auto p = alcal::read_csv(d.file("p.csv"));
  const double mean =
      (p.values.middleRows(7, 3) - labeled.values.middleRows(7, 3)).colwise().norm().mean();
  CHECK(mean < 0.2);
  CHECK(mean > 0.5 * residual);
  // A hybrid over the file keeps its joint errors, and predict --gravity bends its base:
  // the file's own gravity gives the same bytes, twice that gravity other poses.
  REQUIRE(run_cli("train --labeled " + d.file("a.csv") + " --hybrid " + d.file("je.toml") +
                  " --epochs 1 --seed 1 --out " + d.file("h.alm"))
              .status == 0);
  std::string gravity = "0,0,-9.81", doubled = "0,0,-19.62";
  const std::string file = alcal::test::read_text(d.file("je.toml"));
  if (const auto at = file.find("\ngravity = ["); at != std::string::npos) {
    std::istringstream g(file.substr(at + 12, file.find(']', at) - at - 12));
    double x, y, z;
    char comma;
    g >> x >> comma >> y >> comma >> z;
    gravity = alcal::exact_number(x) + "," + alcal::exact_number(y) + "," + alcal::exact_number(z);
    doubled = alcal::exact_number(2 * x) + "," + alcal::exact_number(2 * y) + "," +
              alcal::exact_number(2 * z);
  }
  const std::string predict = "predict --model " + d.file("h.alm") + " --in " + d.file("q.csv");
  for (const auto& [name, extra] :
       std::vector<std::pair<std::string, std::string>>{{"h0.csv", ""},
                                                        {"h1.csv", " --gravity " + gravity},
                                                        {"h2.csv", " --gravity " + doubled}})
    REQUIRE(run_cli(predict + extra + " --out " + d.file(name)).status == 0);
  CHECK(alcal::test::read_text(d.file("h0.csv")) == alcal::test::read_text(d.file("h1.csv")));
  CHECK(alcal::test::read_text(d.file("h0.csv")) != alcal::test::read_text(d.file("h2.csv")));
  REQUIRE(run_cli("train --labeled " + d.file("a.csv") + " --epochs 1 --seed 1 --out " +
                  d.file("m.alm"))
              .status == 0);
  check_cli_fails("predict --model " + d.file("m.alm") + " --in " + d.file("q.csv") +
                      " --gravity 0,0,-9.81 --out " + d.file("m.csv"),
                  "is a network without kinematics", d.file("m.csv"));
  check_cli_fails(
      "identify --labeled " + d.file("a.csv") + " --compliance lumped --out " + d.file("x.urdf"),
      "this robot is a DH table", d.file("x.urdf"));
  check_cli_fails("calibrate --scenario " + scenario + " --model-kind mlp --compliance lumped " +
                      "--pose-counts 10 --out " + d.file("c.csv"),
                  "--compliance", d.file("c.csv"));
}

TEST_CASE("alcal identify --compliance joints: the links' masses, a payload and gravity") {
  TempDir d("cli-joint-compliance");
  // The iCub arm with a 0.4 kg load at the end of each moving link.
  std::string robot = alcal::test::read_text(alcal::test::data_path("icub_right_arm.toml"));
  for (std::size_t at = robot.find("\nmax = "); at != std::string::npos;
       at = robot.find("\nmax = ", at + 1)) {
    const std::size_t end = robot.find('\n', at + 1);
    robot.insert(end, "\nmass_kg = 0.4\ncom_mm = [0, 0, 0]");
  }
  alcal::test::write_text(d.file("loaded.toml"), robot);
  REQUIRE(
      run_cli("sample --n 80 --seed 2 --label --noise-pos 0.01 --out " + d.file("a.csv")).status ==
      0);
  const std::string identify =
      "identify --labeled " + d.file("a.csv") + " --out " + d.file("j.toml");
  const auto r = run_cli(identify + " --robot " + d.file("loaded.toml") +
                         " --compliance joints --payload-kg 0.3 --payload-com 0,0,40 --gravity "
                         "0,-9.81,0");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  const std::string written = alcal::test::read_text(d.file("j.toml"));
  CHECK(written.find("compliance = \"joints\"") != std::string::npos);
  CHECK(written.find("payload_kg = 0.29999") != std::string::npos);  // %.17g of 0.3
  CHECK(written.find("name = \"j6 compliance\"") != std::string::npos);
  CHECK(written.find("mass_kg = 0.4") != std::string::npos);
  // The arm the poses came from is rigid: the identified compliances are the noise's.
  const alcal::DhChain back = alcal::load_robot(d.file("j.toml"));
  REQUIRE(back.joint_errors() != nullptr);
  CHECK(back.joint_errors()->values.cwiseAbs().maxCoeff() < 0.01 * alcal::kDeg);
  // --gravity replaced the file's (-9.81, 0, 0), for the chain and its joint errors.
  CHECK(back.gravity() == Eigen::Vector3d(0, -9.81, 0));
  CHECK(back.joint_errors()->gravity == Eigen::Vector3d(0, -9.81, 0));
  std::filesystem::remove(d.file("j.toml"));
  check_cli_fails(identify + " --compliance joints", "needs the links' masses", d.file("j.toml"));
  check_cli_fails(identify + " --robot " + d.file("loaded.toml") + " --payload-kg 1",
                  "--payload-kg is set", d.file("j.toml"));
  check_cli_fails(identify + " --gravity 0,0", "--gravity", d.file("j.toml"));
  check_cli_fails(
      identify + " --robot " + d.file("loaded.toml") + " --compliance joints --payload-com 0,0,40",
      "--payload-com is set without a payload mass", d.file("j.toml"));
  // A robot that already has joint errors identifies its own, not another shape.
  REQUIRE(run_cli(identify + " --robot " + d.file("loaded.toml") + " --harmonics 1").status == 0);
  alcal::test::write_text(d.file("h1.toml"), alcal::test::read_text(d.file("j.toml")));
  std::filesystem::remove(d.file("j.toml"));
  check_cli_fails(identify + " --robot " + d.file("h1.toml") + " --compliance joints",
                  "already has joint errors (compliance none, 1 harmonics)", d.file("j.toml"));
  check_cli_fails("sample --scenario " + alcal::test::data_path("scenarios/compliant.toml") +
                      " --gravity 0,0,-9.81 --n 2 --out " + d.file("s.csv"),
                  "excludes", d.file("s.csv"));
}

TEST_CASE(
    "alcal identify --labeled --harmonics --out x.urdf: the geometry, and its error as written") {
  TempDir d("cli-joint-errors-urdf");
  const std::string panda = alcal::test::data_path("franka_panda.urdf");
  const std::string robot = " --robot " + panda + " --tip panda_hand_tcp";
  REQUIRE(run_cli("perturb" + robot + " --seed 5 --out " + d.file("true.urdf")).status == 0);
  REQUIRE(run_cli("sample --n 120 --seed 4 --label" + robot + " --true-robot " +
                  d.file("true.urdf") + " --noise-pos 0.02 --out " + d.file("a.csv"))
              .status == 0);
  const auto r = run_cli("identify --labeled " + d.file("a.csv") + robot + " --harmonics 1 --out " +
                         d.file("x.urdf"));
  REQUIRE_MESSAGE(r.status == 0, r.output);
  const auto at = r.output.find("whose error on the measured poses is ");
  REQUIRE(at != std::string::npos);
  const double as_written = std::stod(r.output.substr(at + 37));
  // The file holds exactly what the warning measured: eval of it on the same poses.
  const auto e = run_cli("eval --robot " + d.file("x.urdf") + " --tip panda_hand_tcp --test " +
                         d.file("a.csv"));
  REQUIRE(e.status == 0);
  const auto rows = e.output.substr(e.output.find("\n", e.output.find("position_mm")) + 1);
  const double evaluated = std::stod(rows.substr(rows.find(',') + 1));
  CHECK(std::abs(evaluated - as_written) < 1e-4);
}
