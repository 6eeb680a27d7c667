#include "alcal/nn/mlp.hpp"

#include <doctest/doctest.h>

#include <cmath>

#include "alcal/nn/adam.hpp"
#include "alcal/nn/mc_dropout.hpp"

using namespace alcal;

namespace {
using MatD = Mlp<double>::Matrix;

MatD random_matrix(Eigen::Index r, Eigen::Index c, Rng& rng) {
  MatD m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.uniform(-1.5, 1.5);
  return m;
}

// Largest relative error of the backprop gradient against central differences,
// with the dropout masks fixed by the key (the same masks in every evaluation).
double gradient_error(Activation act, LossKind loss, bool dropout) {
  Rng rng(17);
  MlpConfig cfg{{5, 9, 8, 6, 4}, act, 0.3};
  Mlp<double> net(cfg, rng);
  const int n = 6;
  const MatD X = random_matrix(5, n, rng), T = random_matrix(4, n, rng);
  MlpWorkspace<double> ws(net, n);
  const DropoutKey key{12345, 7};
  const DropoutKey* k = dropout ? &key : nullptr;
  std::vector<double> grad(std::size_t(net.num_params())), dummy(grad.size());
  net.loss_and_gradient(X.data(), T.data(), n, loss, k, nullptr, grad.data(), ws);
  double worst = 0;
  const double h = 1e-6;
  for (Eigen::Index i = 0; i < net.num_params(); ++i) {
    const double p0 = net.params()[i];
    net.params()[i] = p0 + h;
    const double fp =
        net.loss_and_gradient(X.data(), T.data(), n, loss, k, nullptr, dummy.data(), ws);
    net.params()[i] = p0 - h;
    const double fm =
        net.loss_and_gradient(X.data(), T.data(), n, loss, k, nullptr, dummy.data(), ws);
    net.params()[i] = p0;
    const double fd = (fp - fm) / (2 * h);
    const double err = std::abs(fd - grad[std::size_t(i)]) /
                       std::max(1e-3, std::abs(fd) + std::abs(grad[std::size_t(i)]));
    worst = std::max(worst, err);
  }
  return worst;
}
}  // namespace

TEST_CASE("backprop matches central differences for every parameter") {
  for (Activation act : {Activation::Relu, Activation::Tanh})
    for (LossKind loss : {LossKind::L1, LossKind::Mse, LossKind::Huber})
      for (bool dropout : {false, true}) {
        CAPTURE(int(act));
        CAPTURE(int(loss));
        CAPTURE(dropout);
        CHECK(gradient_error(act, loss, dropout) <= 1e-6);
      }
}

TEST_CASE("Adam equals a scalar reference step by step on a quadratic") {
  // f(x) = 0.5 * sum c_i (x_i - t_i)^2, gradient c_i (x_i - t_i).
  const int n = 5;
  const double c[n] = {1, 10, 0.1, 3, 0.5}, t[n] = {1, -2, 3, 0.5, -1};
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n), g(n);
  AdamOptions o;
  o.learning_rate = 0.05;
  Adam<double> adam(n, o);
  double rx[n] = {0, 0, 0, 0, 0}, m[n] = {0}, v[n] = {0};
  for (int step = 1; step <= 100; ++step) {
    for (int i = 0; i < n; ++i) g[i] = c[i] * (x[i] - t[i]);
    adam.step(x.data(), g.data());
    for (int i = 0; i < n; ++i) {
      const double gi = c[i] * (rx[i] - t[i]);
      m[i] = 0.9 * m[i] + 0.1 * gi;
      v[i] = 0.999 * v[i] + 0.001 * gi * gi;
      const double mh = m[i] / (1 - std::pow(0.9, step)), vh = v[i] / (1 - std::pow(0.999, step));
      rx[i] -= 0.05 * mh / (std::sqrt(vh) + 1e-8);
      CHECK(x[i] == doctest::Approx(rx[i]).epsilon(1e-12));
    }
  }
  for (int i = 0; i < n; ++i) CHECK(std::abs(x[i] - t[i]) < 0.2);
}

TEST_CASE("dropout drops at rate p and preserves the expected activation") {
  Rng rng(3);
  const int width = 1000, n = 1000;  // 10^6 mask draws
  MlpConfig cfg{{1, width, 1}, Activation::Relu, 0.5};
  Mlp<float>::Vector params = Mlp<float>::Vector::Zero(Mlp<float>::num_params(cfg.sizes));
  params.segment(width, width)
      .setConstant(1.0f);  // W_0 = 0, b_0 = 1: every hidden unit is 1 before dropout
  // W_0 = 0, b_0 = 1: every hidden unit is 1 before dropout, 2 if kept, 0 if dropped;
  // W_1 = 1, b_1 = 0: the output is the sum of the kept activations.
  params.segment(2 * width, width).setConstant(1.0f);
  const Mlp<float> sum_net(cfg, params);
  MlpWorkspace<float> ws(sum_net, n);
  const Eigen::MatrixXf X = Eigen::MatrixXf::Zero(1, n);
  const DropoutKey key{99, 0};
  sum_net.forward(X.data(), n, &key, nullptr, ws);
  const double total = ws.output(n).cast<double>().sum();  // = 2 * kept
  const double kept = total / 2.0, draws = double(width) * n;
  const double sd = std::sqrt(draws * 0.25);
  CHECK(std::abs(kept - draws / 2) < 3 * sd);
  CHECK(std::abs(total / draws - 1.0) < 3 * 2 * sd / draws);  // expected activation preserved
}

TEST_CASE("MC dropout equals an explicit computation from T stored passes, for 1 and 2 threads") {
  Rng rng(5);
  Mlp<float> net(MlpConfig{{7, 32, 16, 7}, Activation::Relu, 0.5}, rng);
  const Eigen::Index N = 700;  // spans several blocks
  Eigen::MatrixXf X(7, N);
  for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = float(rng.uniform(-2, 2));
  McDropoutOptions o{25, 4242, 1};
  Eigen::MatrixXf mean1, std1, mean2, std2;
  mc_dropout(net, X, o, mean1, std1);
  o.threads = 2;
  mc_dropout(net, X, o, mean2, std2);
  CHECK(mean1 == mean2);
  CHECK(std1 == std2);
  // Reference: T whole-pool passes stored separately, then mean and unbiased std.
  MlpWorkspace<float> ws(net, N);
  std::vector<Eigen::MatrixXf> passes;
  for (int t = 0; t < 25; ++t) {
    const DropoutKey key{4242, std::uint64_t(t)};
    net.forward(X.data(), N, &key, nullptr, ws);
    passes.push_back(ws.output(N));
  }
  double worst = 0;
  for (Eigen::Index c = 0; c < N; ++c)
    for (int r = 0; r < 7; ++r) {
      double m = 0;
      for (auto& p : passes) m += p(r, c);
      m /= 25;
      double ss = 0;
      for (auto& p : passes) ss += (p(r, c) - m) * (p(r, c) - m);
      worst =
          std::max(worst, std::abs(std::sqrt(ss / 24) - std1(r, c)) + std::abs(m - mean1(r, c)));
    }
  CHECK(worst < 1e-4);
}
