// alcal export --format c: the header builds warning-free for the host and a Cortex-M4,
// and its poses equal alcal predict's (the library in float and double) within float
// rounding, on the host and on an emulated Cortex-M4 (QEMU's mps2-an386).
#include "alcal/export/c_header.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "alcal/core/error.hpp"
#include "alcal/io/csv.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/joint_errors.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/kinematics/true_robot.hpp"
#include "alcal/model/model.hpp"
#include "test_support.hpp"

using namespace alcal;
using alcal::test::run_cli;
using alcal::test::run_shell;
using alcal::test::TempDir;

namespace {
const std::string kEmbedded = std::string(ALCAL_TESTS_DIR) + "/embedded";
const std::string kWarnings =
    "-std=c99 -O2 -Wall -Wextra -Wpedantic -Wdouble-promotion -Wshadow -Werror";
const std::string kCortexM4 =
    "arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16";

// The full-size thesis network (7-256-128-64-7) with its PyTorch-style initial weights.
Model plain_model(const DhChain& robot, Rng& rng) {
  const Eigen::MatrixXd Q = sample_configurations(robot, 500, rng);
  return Model{Mlp<float>(MlpConfig{}, rng), Standardizer::fit(Q),
               Standardizer::fit(robot.forward_batch(Q))};
}

// A hybrid model with sin/cos features on the nominal iCub whose correction network is
// random (not zero) and scaled to the corrections of a perturbed robot.
Model hybrid(const DhChain& robot, Rng& rng) {
  const Eigen::MatrixXd Q = sample_configurations(robot, 500, rng);
  const DhChain truth =
      perturb(robot, {.a_mm = 2, .d_mm = 2, .alpha_deg = 1, .offset_deg = 1}, rng);
  Model m = hybrid_model(MlpConfig{}, Q, robot, rng);
  m.net.params() = Mlp<float>(m.net.config(), rng).params();
  m.output = correction_standardizer(m.network_targets(Q, truth.forward_batch(Q)));
  return m;
}

// `hybrid` over the iCub with joint errors of `shape`: its links loaded for the joints form,
// every term's value drawn (deflections of a few hundredths of a degree).
Model hybrid_with_joint_errors(const DhChain& robot, const JointErrorShape& shape, Rng& rng) {
  std::vector<DhLink> links = robot.links();
  for (DhLink& l : links) {
    l.mass_kg = rng.uniform(0.2, 1.5);
    l.moment_kg_mm = 30 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
  }
  const DhChain loaded = DhChain(links, robot.base(), robot.name()).with_gravity(robot.gravity());
  auto e = std::make_shared<JointErrors>(zero_joint_errors(loaded, shape));
  for (Eigen::Index p = 0; p < e->values.size(); ++p)
    e->values[p] =
        0.03 * M_PI / 180 * rng.normal() * (e->terms[std::size_t(p)].compliance() ? 0.3 : 1);
  Model m = hybrid(loaded.with_joint_errors(e), rng);
  return m;
}

// A gear ratio for every other joint.
std::vector<double> gear_ratios(const DhChain& robot) {
  std::vector<double> n;
  for (int j = 0; j < robot.dof(); ++j) n.push_back(j % 2 ? 0.0 : 80.0 + 20.0 * j);
  return n;
}

// The robot in origin form (URDF joints) with every active joint turned about an axis of
// its own, not z, and a fixed tool link after it.
DhChain urdf_like(const DhChain& robot, Rng& rng) {
  const DhChain origins = origin_form(robot);
  std::vector<ChainLink> links;
  for (const ChainLink& l : origins.links()) {
    if (l.fixed) {
      links.push_back(l);
      continue;
    }
    const Eigen::Vector3d axis(rng.normal(), rng.normal(), rng.normal());
    links.push_back(joint_link(l.origin, axis.normalized(), l.min, l.max));
    links.back().offset = 0.1 * rng.normal();
  }
  Pose tool;
  tool.t = Eigen::Vector3d(10, -20, 60);
  tool.R = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  links.push_back(fixed_link(tool));
  return DhChain(links, robot.base(), "urdf-like").with_gravity(robot.gravity());
}

// Configurations inside the limits as float degrees (what the C API takes), so that the
// header and alcal predict read the same numbers.
Eigen::MatrixXf float_degrees(const DhChain& robot, int n, Rng& rng) {
  const Eigen::MatrixXd Q = sample_configurations(robot, n, rng);
  const Eigen::VectorXd mid = (robot.lower() + robot.upper()) / 2;
  Eigen::MatrixXf D(Q.rows(), n);
  for (int c = 0; c < n; ++c)
    D.col(c) = ((mid + 0.999 * (Q.col(c) - mid)) * (180.0 / M_PI)).cast<float>();
  return D;
}

std::string configuration_csv(const Eigen::MatrixXf& D) {
  std::string s;
  for (Eigen::Index j = 0; j < D.rows(); ++j) s += (j ? ",q" : "q") + std::to_string(j);
  s += "\n";
  char buf[32];
  for (Eigen::Index c = 0; c < D.cols(); ++c)
    for (Eigen::Index j = 0; j < D.rows(); ++j) {
      std::snprintf(buf, sizeof buf, "%.9g%s", double(D(j, c)), j + 1 < D.rows() ? "," : "\n");
      s += buf;
    }
  return s;
}

// The same configurations as a C table for the firmware.
std::string configuration_table(const Eigen::MatrixXf& D) {
  std::string s =
      "#define CONFIGURATION_COUNT " + std::to_string(D.cols()) +
      "\nstatic const float configurations[CONFIGURATION_COUNT][ALCAL_MODEL_JOINTS] = {\n";
  char buf[32];
  for (Eigen::Index c = 0; c < D.cols(); ++c) {
    s += "  {";
    for (Eigen::Index j = 0; j < D.rows(); ++j) {
      std::snprintf(buf, sizeof buf, "%.9gf%s", double(D(j, c)), j + 1 < D.rows() ? ", " : "");
      s += buf;
    }
    s += c + 1 < D.cols() ? "},\n" : "}\n";
  }
  return s + "};\n";
}

// Poses (7 × N) printed by a C program, one x,y,z,qw,qx,qy,qz line each.
Eigen::MatrixXd parse_poses(const std::string& text, const std::string& source) {
  return parse_csv("x,y,z,qw,qx,qy,qz\n" + text, source).values;
}

struct PoseDistance {
  double position_mm = 0, rotation_rad = 0;
};
// The largest position and rotation differences between the columns of A and B.
PoseDistance max_distance(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  PoseDistance d;
  REQUIRE(A.rows() == 7);
  REQUIRE(A.cols() == B.cols());
  for (Eigen::Index c = 0; c < A.cols(); ++c) {
    d.position_mm = std::max(d.position_mm, (A.col(c).head<3>() - B.col(c).head<3>()).norm());
    const Eigen::Quaterniond a(A(3, c), A(4, c), A(5, c), A(6, c)),
        b(B(3, c), B(4, c), B(5, c), B(6, c));
    d.rotation_rad = std::max(d.rotation_rad, a.normalized().angularDistance(b.normalized()));
  }
  return d;
}

// A directory with plain.alm, hybrid.alm and 1000 configurations (configurations.csv).
struct ExportFixture {
  TempDir dir{"export"};
  DhChain robot = default_robot();
  Eigen::MatrixXf degrees;
  ExportFixture() {
    Rng rng(16);
    save_model(dir.file("plain.alm"), plain_model(robot, rng));
    save_model(dir.file("hybrid.alm"), hybrid(robot, rng));
    save_model(dir.file("lumped.alm"),
               hybrid_with_joint_errors(robot,
                                        {.compliance = ComplianceForm::Lumped,
                                         .harmonics = 2,
                                         .gear_harmonics = 1,  // the motors' angles too
                                         .gear_ratios = gear_ratios(robot)},
                                        rng));
    save_model(dir.file("joints.alm"),
               hybrid_with_joint_errors(robot,
                                        {.compliance = ComplianceForm::Joints,
                                         .payload_kg = 0.5,
                                         .payload_com_mm = Eigen::Vector3d(0, 10, 50)},
                                        rng));
    const DhChain urdf = urdf_like(robot, rng);
    save_model(dir.file("urdf.alm"), hybrid(urdf, rng));
    save_model(dir.file("urdf_joints.alm"),
               hybrid_with_joint_errors(
                   urdf, {.compliance = ComplianceForm::Joints, .harmonics = 1}, rng));
    save_model(dir.file("urdf_lumped.alm"),
               hybrid_with_joint_errors(urdf, {.compliance = ComplianceForm::Lumped}, rng));
    degrees = float_degrees(robot, 1000, rng);
    alcal::test::write_text(dir.file("configurations.csv"), configuration_csv(degrees));
  }
  // alcal predict's poses of the configurations (7 × 1000).
  Eigen::MatrixXd reference(const std::string& model) const {
    const auto r =
        run_cli("predict --model " + dir.file(model + ".alm") + " --in " +
                dir.file("configurations.csv") + " --out " + dir.file(model + "-ref.csv"));
    REQUIRE(r.status == 0);
    return read_csv(dir.file(model + "-ref.csv")).values.bottomRows(7);
  }
  // Exports `model` into <dir>/<model>/model.h.
  std::string export_header(const std::string& model, const std::string& extra = "") const {
    std::filesystem::create_directories(dir.file(model));
    const std::string header = dir.file(model + "/model.h");
    const auto r = run_cli("export --model " + dir.file(model + ".alm") + " --format c --out " +
                           header + extra);
    CAPTURE(r.output);
    REQUIRE(r.status == 0);
    return dir.file(model);
  }
};
}  // namespace

TEST_CASE("the exported C header builds warning-free with gcc -std=c99 and for a Cortex-M4" *
          doctest::test_suite("slow")) {
  ExportFixture f;
  for (const std::string model : {"plain", "hybrid", "urdf_joints"}) {
    CAPTURE(model);
    const std::string inc = f.export_header(model);
    // Two translation units include it (static inline: no duplicate symbols), one without
    // calling it (no unused-function or unused-variable warnings).
    alcal::test::write_text(
        inc + "/use.c",
        "#include \"model.h\"\n"
        "void use(const float *q, float *pose);\n"
        "void use(const float *q, float *pose) { alcal_model_predict(q, pose); }\n");
    alcal::test::write_text(inc + "/include_only.c",
                            "#include \"model.h\"\nint main(void) { return 0; }\n");
    const auto host =
        run_shell("cd " + inc + " && gcc " + kWarnings + " use.c include_only.c -lm -o host");
    CAPTURE(host.output);
    CHECK(host.status == 0);
    const auto m4 =
        run_shell("cd " + inc + " && " + kCortexM4 + " " + kWarnings + " -c use.c include_only.c");
    CAPTURE(m4.output);
    CHECK(m4.status == 0);
  }
  // --prefix names every symbol and macro.
  const std::string inc = f.export_header("plain", " --prefix arm_model");
  const std::string header = alcal::test::read_text(inc + "/model.h");
  CHECK(header.find("alcal_model") == std::string::npos);
  alcal::test::write_text(
      inc + "/use.c",
      "#include \"model.h\"\n"
      "void use(const float q[ARM_MODEL_JOINTS], float *pose);\n"
      "void use(const float q[ARM_MODEL_JOINTS], float *pose) { arm_model_predict(q, pose); }\n");
  const auto r = run_shell("cd " + inc + " && gcc " + kWarnings + " -c use.c");
  CAPTURE(r.output);
  CHECK(r.status == 0);
  // Nothing of libc beyond <math.h>, and no mutable globals.
  CHECK(header.find("#include <math.h>") != std::string::npos);
  CHECK(header.find("#include", header.find("#include <math.h>") + 1) == std::string::npos);
  CHECK(header.find("\nstatic float") == std::string::npos);
}

TEST_CASE(
    "the exported C header's poses equal alcal predict's on 1000 configurations, plain, "
    "hybrid, and hybrid over a DH or URDF base with or without joint errors" *
    doctest::test_suite("slow")) {
  ExportFixture f;
  for (const std::string model :
       {"plain", "hybrid", "lumped", "joints", "urdf", "urdf_joints", "urdf_lumped"}) {
    CAPTURE(model);
    const std::string inc = f.export_header(model);
    const auto build = run_shell("gcc " + kWarnings + " -I" + inc + " " + kEmbedded +
                                 "/host_predict.c -lm -o " + inc + "/host_predict");
    CAPTURE(build.output);
    REQUIRE(build.status == 0);
    const auto run = run_shell(inc + "/host_predict < " + f.dir.file("configurations.csv"));
    REQUIRE(run.status == 0);
    const PoseDistance d =
        max_distance(parse_poses(run.output, "host_predict"), f.reference(model));
    MESSAGE(model << ": C header vs alcal predict, max " << d.position_mm << " mm, "
                  << d.rotation_rad << " rad");
    CHECK(d.position_mm < 1e-3);
    CHECK(d.rotation_rad < 1e-5);
  }
}

TEST_CASE("the exported model runs on an emulated Cortex-M4 (mps2-an386) with the host's poses") {
  ExportFixture f;
  const Eigen::MatrixXf some = f.degrees.leftCols(200);
  for (const std::string model : {"plain", "hybrid"}) {
    CAPTURE(model);
    const std::string inc = f.export_header(model);
    alcal::test::write_text(inc + "/configurations.h", configuration_table(some));
    const std::string fw = kEmbedded + "/firmware";
    const auto build = run_shell(
        kCortexM4 + " " + kWarnings + " -I" + inc + " -nostartfiles --specs=rdimon.specs -T " + fw +
        "/mps2_an386.ld " + fw + "/startup.c " + fw + "/main.c -lm -o " + inc + "/fw.elf");
    CAPTURE(build.output);
    REQUIRE(build.status == 0);
    const auto size = run_shell("arm-none-eabi-size " + inc + "/fw.elf");
    MESSAGE(model << " firmware (arm-none-eabi-size):\n" << size.output);
    const auto run = run_shell(
        "timeout 120 qemu-system-arm -M mps2-an386 -nographic -monitor none -serial none "
        "-semihosting-config enable=on,target=native -kernel " +
        inc + "/fw.elf");
    REQUIRE_MESSAGE(run.status == 0, run.output);
    const PoseDistance d =
        max_distance(parse_poses(run.output, "firmware"), f.reference(model).leftCols(200));
    MESSAGE(model << ": Cortex-M4 vs alcal predict, max " << d.position_mm << " mm, "
                  << d.rotation_rad << " rad");
    CHECK(d.position_mm < 1e-3);
    CHECK(d.rotation_rad < 1e-5);
  }
}

TEST_CASE(
    "alcal export rejects what the C path does not support, bad prefixes and unknown formats") {
  TempDir d("export-bad");
  Rng rng(3);
  const DhChain robot = default_robot();
  const Eigen::MatrixXd Q = sample_configurations(robot, 20, rng);
  const Model position_only{Mlp<float>(MlpConfig{{7, 16, 3}}, rng), Standardizer::fit(Q),
                            Standardizer::fit(robot.forward_batch(Q).topRows(3))};
  save_model(d.file("position.alm"), position_only);
  save_model(d.file("plain.alm"), plain_model(robot, rng));
  std::vector<ChainLink> links = origin_form(robot).links();
  links.push_back(joint_link(Pose{}, Eigen::Vector3d::UnitZ(), 0, 100, true));
  save_model(d.file("prismatic.alm"),
             hybrid(DhChain(links, robot.base(), "slider").with_gravity(robot.gravity()), rng));
  const std::string out = d.file("model.h");
  auto fails = [&](const std::string& args, const std::string& text) {
    alcal::test::check_cli_fails(args, text, out);
  };
  fails("export --model " + d.file("position.alm") + " --format c --out " + out,
        "position.alm: C export: the network has 3 outputs; the C path supports pose networks (7 "
        "outputs) only");
  fails("export --model " + d.file("prismatic.alm") + " --format c --out " + out,
        "has a prismatic joint; the C path computes revolute joints only");
  fails("export --model " + d.file("plain.alm") + " --format c --prefix 9lives --out " + out,
        "C export: the prefix '9lives' is not a C identifier");
  fails("export --model " + d.file("plain.alm") + " --format onnx --out " + out,
        "--format: unknown format 'onnx' (known: c)");
  fails("export --model " + d.file("plain.alm") + " --out " + out, "--format is required");
  CHECK_THROWS_AS(export_c_header(position_only), ConfigError);
}
