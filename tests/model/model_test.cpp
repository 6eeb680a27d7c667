#include "alcal/model/model.hpp"

#include <doctest/doctest.h>

#include <cstdlib>
#include <cstring>

#include "alcal/core/error.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/joint_errors.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/kinematics/true_robot.hpp"
#include "alcal/nn/trainer.hpp"
#include "test_support.hpp"

using namespace alcal;

namespace {
// A model trained on `n` random iCub samples (no dropout in training, Adam 1e-3).
Model trained_model(int n, int epochs, std::uint64_t seed) {
  const DhChain robot = default_robot();
  Rng rng(seed);
  const Eigen::MatrixXd Q = sample_configurations(robot, n, rng);
  const Eigen::MatrixXd Y = robot.forward_batch(Q);
  Model m{Mlp<float>(MlpConfig{}, rng), Standardizer::fit(Q), Standardizer::fit(Y)};
  Adam<float> adam(m.net.num_params(), {.learning_rate = 1e-3});
  TrainOptions o;
  o.epochs = epochs;
  o.batch_size = 25;
  o.learning_rate = 1e-3;
  o.dropout = false;
  train(m.net, adam, m.standardize_inputs(Q), m.standardize_outputs(Y), o, rng);
  return m;
}

double mean_position_error(const Model& m, std::uint64_t seed) {
  const DhChain robot = default_robot();
  Rng rng(seed);
  const Eigen::MatrixXd Q = sample_configurations(robot, 1000, rng);
  const Eigen::MatrixXd err = m.predict_poses(Q).topRows(3) - robot.forward_batch(Q).topRows(3);
  return err.colwise().norm().mean();
}
}  // namespace

TEST_CASE("the MLP learns the iCub FK from 3000 random samples") {
  const Model m = trained_model(3000, 60, 1);
  const double err = mean_position_error(m, 99);
  MESSAGE("mean position error after 60 epochs: " << err << " mm");
  // An untrained network or a broken backprop stays above 100 mm (the workspace spans ~900 mm).
  CHECK(err < 25.0);
  // Same seed, same weights, bit for bit.
  CHECK(trained_model(300, 3, 1).net.params() == trained_model(300, 3, 1).net.params());
}

TEST_CASE("save then load gives bit-identical predictions") {
  test::TempDir d("model");
  const Model m = trained_model(200, 2, 3);
  save_model(d.file("m.alm"), m);
  const Model r = load_model(d.file("m.alm"));
  Rng rng(4);
  const Eigen::MatrixXd Q = sample_configurations(default_robot(), 100, rng);
  CHECK(r.predict_poses(Q) == m.predict_poses(Q));
  CHECK(serialize_model(r) == serialize_model(m));
}

TEST_CASE("corrupt model files give errors that say what is wrong") {
  Rng rng(1);
  const Model m{Mlp<float>(MlpConfig{{7, 4, 7}}, rng),
                Standardizer::fit(Eigen::MatrixXd::Random(7, 10)),
                Standardizer::fit(Eigen::MatrixXd::Random(7, 10))};
  const std::string good = serialize_model(m);
  auto error_of = [](const std::string& bytes) {
    try {
      deserialize_model(bytes, "m.alm");
    } catch (const FileError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(error_of(good) == "no error");
  CHECK(error_of("hello world, not a model") ==
        "m.alm: not an alcal model file (wrong magic) (byte 0)");
  std::string v = good;
  v[8] = 7;
  CHECK(error_of(v) ==
        "m.alm: unknown model file version 7 (this alcal reads versions 1 to 5) (byte 12)");
  std::string swapped = good;  // a writer of the other byte order
  std::swap(swapped[8], swapped[11]);
  std::swap(swapped[9], swapped[10]);
  CHECK(error_of(swapped) ==
        "m.alm: the file is big-endian (version 2 written in the other byte order); alcal model "
        "files are "
        "little-endian on every machine (byte 12)");
  for (std::size_t cut : {std::size_t(10), std::size_t(30), good.size() / 2, good.size() - 1})
    CHECK(error_of(good.substr(0, cut)).find("truncated file") != std::string::npos);
  std::string flipped = good;
  flipped[100] ^= 0x10;
  CHECK(error_of(flipped).find("checksum mismatch") != std::string::npos);
  CHECK(error_of(good + "x") == "m.alm: unexpected bytes after the end of the model (byte " +
                                    std::to_string(good.size()) + ")");
  std::string huge = good;
  const std::uint32_t big = 1u << 30;
  std::memcpy(&huge[16], &big, 4);  // first layer size
  CHECK(error_of(huge).find("layer size 1073741824 is not in [1, 65536]") != std::string::npos);
  CHECK_THROWS_WITH_AS(load_model("/nonexistent/m.alm"),
                       doctest::Contains("/nonexistent/m.alm: cannot open"), FileError);
}

namespace {
// A hybrid model on the iCub arm whose network is random (not zero).
Model random_hybrid(std::uint64_t seed) {
  const DhChain robot = default_robot();
  Rng rng(seed);
  const Eigen::MatrixXd Q = sample_configurations(robot, 50, rng);
  Model m{Mlp<float>(MlpConfig{{7, 16, 7}}, rng), Standardizer::fit(Q), {}, robot};
  m.output = correction_standardizer(Eigen::MatrixXd::Random(7, 20) * 0.01);
  return m;
}

std::string with_checksum(std::string body) {  // the file format's FNV-1a trailer
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : body) h = (h ^ c) * 1099511628211ULL;
  body.append(reinterpret_cast<const char*>(&h), 8);
  return body;
}
}  // namespace

TEST_CASE("a hybrid model's corrections compose with its base robot to the measured pose") {
  const DhChain robot = default_robot();
  PerturbationSigmas sigmas{2, 2, 1, 1};
  Rng prng(5);
  const DhChain truth = perturb(robot, sigmas, prng);
  Model m = random_hybrid(6);
  Rng rng(7);
  const Eigen::MatrixXd Q = sample_configurations(robot, 40, rng);
  const Eigen::MatrixXd Y = truth.forward_batch(Q), D = m.network_targets(Q, Y);
  const Eigen::MatrixXd B = robot.forward_batch(Q);
  for (Eigen::Index c = 0; c < Q.cols(); ++c) {
    CHECK((D.col(c).head<3>() - (Y.col(c).head<3>() - B.col(c).head<3>())).norm() < 1e-12);
    const Eigen::Matrix3d Rb = rotation_from_quaternion(B.col(c).tail<4>());
    const Eigen::Matrix3d Rd = rotation_from_quaternion(D.col(c).tail<4>());
    CHECK((Rb * Rd - rotation_from_quaternion(Y.col(c).tail<4>())).norm() < 1e-12);
  }
  // The base robot's own poses are the identity correction.
  const Eigen::MatrixXd I = m.network_targets(Q, B);
  CHECK(I.topRows(3).norm() < 1e-9);
  CHECK((I.row(3).array() - 1).abs().maxCoeff() < 1e-12);
  // A zero network output is the base robot; predictions compose with it.
  m.net.params().setZero();
  CHECK((m.predict_poses(Q) - B).cwiseAbs().maxCoeff() < 1e-9);
  // The standardized label of iGS is the standardized correction.
  CHECK((m.standardized_label(Q.col(3).data(), Y.col(3)) - m.output.apply(D.col(3))).norm() <
        1e-12);
}

TEST_CASE("hybrid models round-trip through the file; version 1 files still load") {
  const Model m = random_hybrid(8);
  const std::string bytes = serialize_model(m);
  const Model r = deserialize_model(bytes, "h.alm");
  REQUIRE(r.base);
  CHECK(serialize_model(r) == bytes);
  Rng rng(9);
  const Eigen::MatrixXd Q = sample_configurations(*m.base, 30, rng);
  CHECK(r.predict_poses(Q) == m.predict_poses(Q));
  // A version-1 file: version field 1, no hybrid flag.
  Model plain = m;
  plain.base.reset();
  std::string v1 = serialize_model(plain);
  v1.resize(v1.size() - 9);  // drop the checksum and the hybrid flag
  const std::uint32_t one = 1;
  std::memcpy(&v1[8], &one, 4);
  const Model old = deserialize_model(with_checksum(v1), "old.alm");
  CHECK(!old.base);
  CHECK(old.predict_poses(Q) == plain.predict_poses(Q));
  // A base robot whose joints do not match the network.
  std::string bad = bytes.substr(0, bytes.size() - 8);
  const std::size_t links_at = bad.size() - 10 * (7 * 8 + 1) - 4;
  std::uint32_t links;
  std::memcpy(&links, &bad[links_at], 4);
  REQUIRE(links == 10);
  bad[links_at + 4 + 3 * (7 * 8 + 1) + 4 * 8] = 1;  // link 3 (an arm joint) becomes fixed
  CHECK_THROWS_WITH_AS(
      deserialize_model(with_checksum(bad), "b.alm"),
      doctest::Contains("b.alm: the base robot has 6 joints; the network takes 7 inputs"),
      FileError);
}

TEST_CASE("a hybrid model of a URDF arm (origin links) keeps its base's origins: version 3") {
  Model m = random_hybrid(11);
  m.base = origin_form(*m.base);  // the chain as URDF would give it
  REQUIRE(!m.base->all_dh());
  const std::string bytes = serialize_model(m);
  std::uint32_t version = 0;
  std::memcpy(&version, &bytes[8], 4);
  CHECK(version == 3);
  const Model r = deserialize_model(bytes, "u.alm");
  REQUIRE(r.base);
  CHECK(!r.base->all_dh());
  CHECK(serialize_model(r) == bytes);
  Rng rng(12);
  const Eigen::MatrixXd Q = sample_configurations(*m.base, 30, rng);
  CHECK(r.predict_poses(Q) == m.predict_poses(Q));
  // The DH form of the same arm predicts the same poses, with a version-2 file.
  Model dh = m;
  dh.base = random_hybrid(11).base;
  std::memcpy(&version, &serialize_model(dh)[8], 4);
  CHECK(version == 2);
  CHECK((dh.predict_poses(Q) - r.predict_poses(Q)).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("a hybrid model over a base with joint errors keeps them and its loads: version 4") {
  for (const ComplianceForm form : {ComplianceForm::Lumped, ComplianceForm::Joints}) {
    CAPTURE(to_string(form));
    Model m = random_hybrid(13);
    std::vector<DhLink> links = m.base->links();
    for (std::size_t k = 0; k < links.size(); ++k) {
      links[k].mass_kg = 0.1 * double(k + 1);
      links[k].moment_kg_mm = Eigen::Vector3d(1, -2, 3) * double(k);
    }
    const DhChain loaded =
        DhChain(links, m.base->base(), m.base->name()).with_gravity(Eigen::Vector3d(-9.81, 0, 1));
    auto e = std::make_shared<JointErrors>(
        zero_joint_errors(loaded, {.compliance = form,
                                   .harmonics = 1,
                                   .payload_kg = form == ComplianceForm::Joints ? 0.2 : 0.0}));
    for (Eigen::Index p = 0; p < e->values.size(); ++p) e->values[p] = 1e-4 * double(p % 7 + 1);
    std::uint32_t version = 0;
    // Loads alone change no prediction: the version-2 bytes of the same model.
    Model unloaded = m;
    m.base = loaded;
    std::memcpy(&version, &serialize_model(m)[8], 4);
    CHECK(version == 2);
    CHECK(serialize_model(m) == serialize_model(unloaded));
    m.base = loaded.with_joint_errors(e);
    const std::string bytes = serialize_model(m);
    std::memcpy(&version, &bytes[8], 4);
    CHECK(version == 4);
    const Model r = deserialize_model(bytes, "j.alm");
    REQUIRE(r.base);
    REQUIRE(r.base->joint_errors() != nullptr);
    CHECK(r.base->joint_errors()->values == e->values);
    CHECK(r.base->gravity() == loaded.gravity());
    CHECK(serialize_model(r) == bytes);
    Rng rng(14);
    const Eigen::MatrixXd Q = sample_configurations(*m.base, 30, rng);
    CHECK(r.predict_poses(Q) == m.predict_poses(Q));
    // The joint errors matter: without them the poses differ.
    Model rigid = m;
    rigid.base = m.base->with_joint_errors(nullptr);
    CHECK((rigid.predict_poses(Q) - m.predict_poses(Q)).cwiseAbs().maxCoeff() > 1e-3);
  }
}

TEST_CASE("a base with harmonics of the motors' angles keeps its gear ratios: version 5") {
  Model m = random_hybrid(15);
  std::vector<double> ratios(std::size_t(m.base->dof()), 0.0);
  ratios[1] = 101.5, ratios[3] = 50;
  auto e = std::make_shared<JointErrors>(
      zero_joint_errors(*m.base, {.gear_harmonics = 2, .gear_ratios = ratios}));
  for (Eigen::Index p = 0; p < e->values.size(); ++p) e->values[p] = 1e-3 * double(p + 1);
  m.base = m.base->with_joint_errors(e);
  const std::string bytes = serialize_model(m);
  std::uint32_t version = 0;
  std::memcpy(&version, &bytes[8], 4);
  CHECK(version == 5);
  const Model r = deserialize_model(bytes, "g.alm");
  REQUIRE(r.base);
  REQUIRE(r.base->joint_errors() != nullptr);
  CHECK(r.base->joint_errors()->shape.gear_ratios == ratios);
  CHECK(serialize_model(r) == bytes);
  Rng rng(16);
  const Eigen::MatrixXd Q = sample_configurations(*m.base, 30, rng);
  CHECK(r.predict_poses(Q) == m.predict_poses(Q));
}

TEST_CASE(
    "sin/cos features: one configuration's input equals the batch's, and the file keeps them") {
  const DhChain robot = default_robot();
  Rng rng(10);
  const Eigen::MatrixXd Q = sample_configurations(robot, 40, rng);
  Model m = hybrid_model(MlpConfig{{7, 16, 7}}, Q, robot, rng);
  CHECK(m.net.input_size() == 14);
  CHECK(m.joints() == 7);
  // Exactly the base robot until trained.
  CHECK((m.predict_poses(Q) - robot.forward_batch(Q)).cwiseAbs().maxCoeff() < 1e-9);
  m.net.params().setRandom();
  const Eigen::MatrixXf X = m.standardize_inputs(Q);
  Eigen::VectorXf one(14);
  for (Eigen::Index c = 0; c < Q.cols(); ++c) {
    m.standardized_input(Q.col(c).data(), one.data());
    CHECK((one - X.col(c)).cwiseAbs().maxCoeff() < 1e-6f);
    CHECK(std::abs(X(0, c) - float((std::sin(Q(0, c)) - m.input.mean[0]) / m.input.std[0])) <
          1e-6f);
    CHECK(std::abs(X(7, c) - float((std::cos(Q(0, c)) - m.input.mean[7]) / m.input.std[7])) <
          1e-6f);
  }
  const Model r = deserialize_model(serialize_model(m), "s.alm");
  CHECK(r.features == InputFeatures::SinCos);
  CHECK(r.predict_poses(Q) == m.predict_poses(Q));
  CHECK_THROWS_WITH_AS(m.predict_poses(Eigen::MatrixXd::Zero(14, 1)),
                       "model expects 7 joint values per configuration, got 14", ConfigError);
}
