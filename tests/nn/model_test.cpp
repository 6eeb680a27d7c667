#include <cstdlib>
#include <cstring>

#include <doctest/doctest.h>

#include "alcal/core/error.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/nn/model.hpp"
#include "alcal/nn/trainer.hpp"
#include "test_support.hpp"

using namespace alcal;

// Counting allocations for the allocation-free test. Normally the executable interposes
// malloc (glibc allows it) and forwards to glibc's allocator; under AddressSanitizer,
// which owns malloc, the sanitizer's allocation hook counts instead.
namespace {
thread_local long g_allocations = 0;
}
#ifdef ALCAL_SANITIZED
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*)(const volatile void*, std::size_t),
                                                        void (*)(const volatile void*));
namespace {
void count_malloc(const volatile void*, std::size_t) { ++g_allocations; }
void ignore_free(const volatile void*) {}
const int g_hooks = __sanitizer_install_malloc_and_free_hooks(count_malloc, ignore_free);
}  // namespace
#else
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void* malloc(std::size_t n) {
  ++g_allocations;
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t a, std::size_t b) {
  ++g_allocations;
  return __libc_calloc(a, b);
}
extern "C" void* realloc(void* p, std::size_t n) {
  ++g_allocations;
  return __libc_realloc(p, n);
}
#endif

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
  const Model m{Mlp<float>(MlpConfig{{7, 4, 7}}, rng), Standardizer::fit(Eigen::MatrixXd::Random(7, 10)),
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
  CHECK(error_of("hello world, not a model") == "m.alm: not an alcal model file (wrong magic) (byte 0)");
  std::string v = good;
  v[8] = 7;
  CHECK(error_of(v) == "m.alm: unknown model file version 7 (this alcal reads version 1) (byte 12)");
  for (std::size_t cut : {std::size_t(10), std::size_t(30), good.size() / 2, good.size() - 1})
    CHECK(error_of(good.substr(0, cut)).find("truncated file") != std::string::npos);
  std::string flipped = good;
  flipped[100] ^= 0x10;
  CHECK(error_of(flipped).find("checksum mismatch") != std::string::npos);
  CHECK(error_of(good + "x") == "m.alm: unexpected bytes after the end of the model (byte " + std::to_string(good.size()) + ")");
  std::string huge = good;
  const std::uint32_t big = 1u << 30;
  std::memcpy(&huge[16], &big, 4);  // first layer size
  CHECK(error_of(huge).find("layer size 1073741824 is not in [1, 65536]") != std::string::npos);
  CHECK_THROWS_WITH_AS(load_model("/nonexistent/m.alm"), doctest::Contains("/nonexistent/m.alm: cannot open"), FileError);
}

TEST_CASE("predict allocates nothing once its workspace is set up") {
  Rng rng(2);
  const Mlp<float> net(MlpConfig{}, rng);
  MlpWorkspace<float> ws(net, 64);
  Eigen::MatrixXf X = Eigen::MatrixXf::Random(7, 64), Y(7, 64);
  float in[7] = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f, 0.7f}, out[7];
  net.predict(X.data(), 64, Y.data(), ws);  // warm-up
  const long before = g_allocations;
  for (int i = 0; i < 10; ++i) {
    net.predict(in, 1, out, ws);
    net.predict(X.data(), 64, Y.data(), ws);
  }
  const long after = g_allocations;
  CHECK(after == before);
  // The counter does count: a plain Eigen temporary allocates.
  Eigen::MatrixXf tmp = X * 2.0f;
  CHECK(g_allocations > after);
}
