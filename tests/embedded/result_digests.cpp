#include "embedded/result_digests.hpp"

#include <cmath>

#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/dh_identification.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/kinematics/true_robot.hpp"
#include "alcal/model/model.hpp"
#include "alcal/nn/trainer.hpp"
#include "alcal/opt/direct.hpp"
#include "alcal/select/selector.hpp"

namespace alcal::test {
namespace {

std::uint64_t fnv1a(const void* data, std::size_t n) {
  std::uint64_t h = 1469598103934665603ULL;
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

template <class M>
ResultDigest digest(const char* name, const M& m) {
  return {name, fnv1a(m.data(), sizeof(m(0)) * std::size_t(m.size()))};
}

}  // namespace

std::vector<ResultDigest> result_digests() {
  std::vector<ResultDigest> out;
  const DhChain robot = default_robot();
  Rng rng(1);
  const Eigen::MatrixXd Q = sample_configurations(robot, 1000, rng);
  out.push_back(digest("sampled configurations (RNG; double)", Q));

  // The C library's functions on their own: the DH kinematics needs sin and cos, the
  // exported C header sinf, cosf and tanhf.
  Eigen::VectorXd sin_cos(2000);
  Eigen::VectorXf sinf_cosf(2000), tanhf(1000);
  for (Eigen::Index i = 0; i < 1000; ++i) {
    const double x = 3.0 * Q.data()[i];
    sin_cos[2 * i] = std::sin(x);
    sin_cos[2 * i + 1] = std::cos(x);
    sinf_cosf[2 * i] = std::sin(float(x));
    sinf_cosf[2 * i + 1] = std::cos(float(x));
    tanhf[i] = std::tanh(float(Q.data()[i]));
  }
  out.push_back(digest("libm sin and cos (double)", sin_cos));
  out.push_back(digest("libm sinf and cosf (float)", sinf_cosf));
  out.push_back(digest("libm tanhf (float)", tanhf));

  const Eigen::MatrixXd Y = robot.forward_batch(Q);
  out.push_back(digest("DH forward kinematics (double)", Y));

  Model m{Mlp<float>(MlpConfig{{7, 64, 64, 7}}, rng), Standardizer::fit(Q), Standardizer::fit(Y)};
  out.push_back(digest("network initialization (float)", m.net.params()));
  out.push_back(digest("standardized inputs (double to float)", m.standardize_inputs(Q)));
  out.push_back(digest("network forward pass of initial weights (float)",
                       m.predict_standardized(m.standardize_inputs(Q))));
  Adam<float> adam(m.net.num_params(), {.learning_rate = 1e-3});
  TrainOptions o;
  o.epochs = 3;
  o.batch_size = 25;
  o.learning_rate = 1e-3;
  train(m.net, adam, m.standardize_inputs(Q), m.standardize_outputs(Y), o, rng);
  out.push_back(digest("network training of 3 epochs (float)", m.net.params()));
  out.push_back(
      digest("network pose predictions (float network; double pose)", m.predict_poses(Q)));

  const DhChain truth =
      perturb(robot, {.a_mm = 1, .d_mm = 1, .alpha_deg = 0.5, .offset_deg = 0.5}, rng);
  const Eigen::MatrixXd Yt = truth.forward_batch(Q);
  const IdentificationResult id = identify_dh(robot, Q.leftCols(100), Yt.leftCols(100));
  out.push_back(digest("DH identification (double)", id.chain.forward_batch(Q.leftCols(10))));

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
  out.push_back(digest("DIRECT of 2000 evaluations (double)", direct));

  for (const Method method : {Method::Gsx, Method::Mcd}) {
    Pool pool(sample_configurations(robot, 2000, rng));
    SelectorOptions s;
    s.method = method;
    s.mc_passes = 10;
    const Eigen::MatrixXd TQ = Q.leftCols(20), TY = Y.leftCols(20);
    const Selection sel = select_from_pool(s, pool, {&TQ, &TY, &m, nullptr}, 20, rng);
    // As 64-bit integers: Eigen::Index is 32 bits wide on armhf, and the digest is of the
    // picks, not of their storage.
    const Eigen::Matrix<std::int64_t, Eigen::Dynamic, 1> picks =
        Eigen::Map<const Eigen::Matrix<Eigen::Index, Eigen::Dynamic, 1>>(
            sel.indices.data(), Eigen::Index(sel.indices.size()))
            .cast<std::int64_t>();
    out.push_back(digest(method == Method::Gsx ? "GSx picks from a pool (double)"
                                               : "McD picks from a pool (float MC dropout)",
                         picks));
  }
  return out;
}

}  // namespace alcal::test
