// Prints a digest (FNV-1a of the bytes) of each kind of result the library computes, so
// that builds for different machines can be compared byte for byte (tools/cross-test
// writes the comparison). Every result comes from a fixed seed.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/dh_identification.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/kinematics/true_robot.hpp"
#include "alcal/model/model.hpp"
#include "alcal/nn/trainer.hpp"
#include "alcal/opt/direct.hpp"
#include "alcal/select/selector.hpp"

using namespace alcal;

namespace {
std::uint64_t fnv1a(const void* data, std::size_t n) {
  std::uint64_t h = 1469598103934665603ULL;
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}
template <class M>
void print(const char* name, const M& m) {
  std::printf("%s,%016llx\n", name,
              static_cast<unsigned long long>(fnv1a(m.data(), sizeof(m(0)) * m.size())));
}
}  // namespace

int main() {
  const DhChain robot = default_robot();
  Rng rng(1);
  const Eigen::MatrixXd Q = sample_configurations(robot, 1000, rng);
  print("sampled configurations (RNG)", Q);
  const Eigen::MatrixXd Y = robot.forward_batch(Q);
  print("DH forward kinematics (double)", Y);

  Model m{Mlp<float>(MlpConfig{{7, 64, 64, 7}}, rng), Standardizer::fit(Q), Standardizer::fit(Y)};
  print("network initialization (float)", m.net.params());
  Adam<float> adam(m.net.num_params(), {.learning_rate = 1e-3});
  TrainOptions o;
  o.epochs = 3;
  o.batch_size = 25;
  o.learning_rate = 1e-3;
  train(m.net, adam, m.standardize_inputs(Q), m.standardize_outputs(Y), o, rng);
  print("network training, 3 epochs (float)", m.net.params());
  print("network pose predictions (float network, double pose)", m.predict_poses(Q));

  const DhChain truth =
      perturb(robot, {.a_mm = 1, .d_mm = 1, .alpha_deg = 0.5, .offset_deg = 0.5}, rng);
  const Eigen::MatrixXd Yt = truth.forward_batch(Q);
  const IdentificationResult id = identify_dh(robot, Q.leftCols(100), Yt.leftCols(100));
  print("DH identification (double)", id.chain.forward_batch(Q.leftCols(10)));

  DirectOptions d;
  d.max_evaluations = 2000;
  const DirectResult r = direct_minimize(
      [](const Eigen::VectorXd& x) {
        double s = 0;
        for (int i = 0; i < x.size(); ++i)
          s += std::sin(3 * x[i] + i) * std::cos(x[(i + 1) % x.size()]);
        return s;
      },
      robot.lower(), robot.upper(), d);
  Eigen::VectorXd direct(8);
  direct << r.x, r.f;
  print("DIRECT, 2000 evaluations (double)", direct);

  for (const Method method : {Method::Gsx, Method::Mcd}) {
    Pool pool(sample_configurations(robot, 2000, rng));
    SelectorOptions s;
    s.method = method;
    s.mc_passes = 10;
    const Eigen::MatrixXd TQ = Q.leftCols(20), TY = Y.leftCols(20);
    const Selection sel = select_from_pool(s, pool, {&TQ, &TY, &m, nullptr}, 20, rng);
    const Eigen::Map<const Eigen::Matrix<Eigen::Index, Eigen::Dynamic, 1>> picks(
        sel.indices.data(), Eigen::Index(sel.indices.size()));
    print(method == Method::Gsx ? "GSx picks from a pool"
                                : "McD picks from a pool (float MC dropout)",
          picks);
  }
  return 0;
}
