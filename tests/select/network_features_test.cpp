#include "alcal/select/network_features.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "alcal/core/error.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "rotation_support.hpp"

using namespace alcal;

namespace {

// A plain model with random weights and fitted standardizers (weights large enough
// that every layer matters).
Model plain_model(Activation act, Rng& rng, const Eigen::MatrixXd& Q) {
  MlpConfig c{{7, 16, 12, 7}, act, 0.0};
  Model m{Mlp<float>(c, rng), Standardizer::fit(Q), {}};
  for (Eigen::Index i = 0; i < m.net.params().size(); ++i)
    m.net.params()[i] = float(0.6 * rng.normal());
  Eigen::MatrixXd Y(7, Q.cols());
  for (Eigen::Index i = 0; i < Y.size(); ++i) Y.data()[i] = rng.normal();
  m.output = Standardizer::fit(Y);
  return m;
}

// The network's standardized output in double, parameters θ, at standardized input x.
Eigen::VectorXd net_output(const MlpConfig& c, const Eigen::VectorXd& theta,
                           const Eigen::VectorXd& x) {
  const Mlp<double> net(c, theta);
  MlpWorkspace<double> ws(net, 1);
  Eigen::VectorXd y(net.output_size());
  net.predict(x.data(), 1, y.data(), ws);
  return y;
}

using alcal::test::rotation_log;

// mean over pairs and outputs of (sketched − exact kernel)² / (9 ‖g‖²‖g'‖² / p), the
// stated variance bound: at most 1 in expectation.
double kernel_error_ratio(const BlockFeatures& f, const std::vector<Eigen::MatrixXd>& G,
                          Eigen::Index p) {
  double sum = 0;
  int count = 0;
  for (std::size_t i = 0; i < G.size(); ++i)
    for (std::size_t j = i; j < G.size(); ++j)
      for (Eigen::Index o = 0; o < G[i].rows(); ++o) {
        const double exact = G[i].row(o).dot(G[j].row(o));
        const double sketched =
            f.block(Eigen::Index(i)).row(o).dot(f.block(Eigen::Index(j)).row(o));
        const double bound = 9 * G[i].row(o).squaredNorm() * G[j].row(o).squaredNorm() / double(p);
        sum += (sketched - exact) * (sketched - exact) / bound;
        ++count;
      }
  return sum / count;
}

}  // namespace

TEST_CASE("network output gradients equal central differences of the network") {
  const DhChain robot = default_robot();
  for (Activation act : {Activation::Tanh, Activation::Relu}) {
    Rng rng(act == Activation::Tanh ? 5 : 6);
    const Eigen::MatrixXd Q = sample_configurations(robot, 50, rng);
    const Model m = plain_model(act, rng, Q);
    const Eigen::VectorXd theta = m.net.params().cast<double>();
    for (Eigen::Index n = 0; n < 3; ++n) {
      const Eigen::MatrixXd G = network_output_gradients(m, Q.col(n).data());
      REQUIRE(G.rows() == 7);
      REQUIRE(G.cols() == theta.size());
      const Eigen::VectorXd x = m.input.apply(Q.col(n));
      const double h = 1e-6;
      double worst = 0;
      for (Eigen::Index j = 0; j < theta.size(); ++j) {
        Eigen::VectorXd tp = theta, tm = theta;
        tp[j] += h;
        tm[j] -= h;
        const Eigen::VectorXd fd =
            (net_output(m.net.config(), tp, x) - net_output(m.net.config(), tm, x)) / (2 * h);
        worst = std::max(worst, (fd - G.col(j)).cwiseAbs().maxCoeff());
      }
      CHECK(worst < 1e-6 * std::max(1.0, G.cwiseAbs().maxCoeff()));
    }
  }
}

TEST_CASE("the gradient sketch's inner products approximate the exact gradient kernel") {
  const DhChain robot = default_robot();
  Rng rng(7);
  const Eigen::MatrixXd Q = sample_configurations(robot, 24, rng);
  const Model m = plain_model(Activation::Relu, rng, Q);
  std::vector<Eigen::MatrixXd> G;
  for (Eigen::Index n = 0; n < Q.cols(); ++n)
    G.push_back(network_output_gradients(m, Q.col(n).data()));
  double rms[2];
  int slot = 0;
  for (Eigen::Index p : {64, 1024}) {
    GradientSketchOptions o;
    o.dimension = p;
    const GradientSketch sketch(m.net.config(), o);
    const BlockFeatures f = sketch.features(m, Q);
    REQUIRE(f.rows_per_candidate == 7);
    REQUIRE(f.dimension() == p);
    // Within the stated variance (the expectation of this ratio is at most 1).
    CHECK(kernel_error_ratio(f, G, p) < 1.0);
    double se = 0, norm = 0;
    for (std::size_t i = 0; i < G.size(); ++i) {
      const Eigen::MatrixXd exact = G[i] * G[0].transpose();
      const Eigen::MatrixXd sk = f.block(Eigen::Index(i)) * f.block(0).transpose();
      se += (sk - exact).diagonal().squaredNorm();
      norm += exact.diagonal().squaredNorm();
    }
    rms[slot++] = std::sqrt(se / norm);
  }
  // The error falls as 1/√p: 16× the dimension, about a quarter of the error.
  CHECK(rms[1] < 0.5 * rms[0]);
  CHECK(rms[1] < 0.25);
  // Fixed seed: the same features for 1 and 2 threads.
  const GradientSketch sketch(m.net.config());
  const Eigen::MatrixXd Q2 = sample_configurations(robot, 300, rng);
  CHECK(sketch.features(m, Q2, 1).Phi == sketch.features(m, Q2, 2).Phi);
}

TEST_CASE("physical gradient features of a hybrid model approximate the pose's own gradients") {
  const DhChain robot = default_robot();
  Rng rng(8);
  const Eigen::MatrixXd Q = sample_configurations(robot, 8, rng);
  Model m = hybrid_model(MlpConfig{{7, 12, 10, 7}}, Q, robot, rng);
  for (Eigen::Index i = 0; i < m.net.params().size(); ++i)
    m.net.params()[i] = float(0.2 * rng.normal());
  Eigen::MatrixXd D(7, 30);
  // Corrections of about 0.5 mm and 0.01 rad, as a real robot's.
  for (Eigen::Index i = 0; i < D.size(); ++i)
    D.data()[i] = (i % 7 < 3 ? 0.5 : 0.005) * rng.normal();
  D.row(3).setOnes();
  m.output = correction_standardizer(D);
  const double sp = 0.1, sr = 0.001;
  // The exact physical rows by central differences of the predicted pose.
  std::vector<Eigen::MatrixXd> G;
  const Eigen::VectorXf theta = m.net.params();
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    Eigen::MatrixXd Gn(6, theta.size());
    for (Eigen::Index j = 0; j < theta.size(); ++j) {
      const float h = 1e-2f;
      Model mp = m, mm = m;
      mp.net.params()[j] += h;
      mm.net.params()[j] -= h;
      const Eigen::VectorXd yp = mp.predict_poses(Q.col(n)), ym = mm.predict_poses(Q.col(n));
      const double step = double(mp.net.params()[j]) - double(mm.net.params()[j]);
      Gn.block(0, j, 3, 1) = (yp.head(3) - ym.head(3)) / step / sp;
      const Eigen::Quaterniond qp(yp[3], yp[4], yp[5], yp[6]), qm(ym[3], ym[4], ym[5], ym[6]);
      Gn.block(3, j, 3, 1) =
          rotation_log(qp.toRotationMatrix() * qm.toRotationMatrix().transpose()) / step / sr;
    }
    G.push_back(Gn);
  }
  GradientSketchOptions o;
  o.dimension = 4096;
  const BlockFeatures f = GradientSketch(m.net.config(), o).physical_features(m, Q, sp, sr);
  REQUIRE(f.rows_per_candidate == 6);
  CHECK(kernel_error_ratio(f, G, o.dimension) < 1.0);
  // And the kernel of every pair is close in relative terms.
  double se = 0, norm = 0;
  for (std::size_t i = 0; i < G.size(); ++i)
    for (std::size_t j = 0; j < G.size(); ++j) {
      const Eigen::MatrixXd exact = G[i] * G[j].transpose();
      const Eigen::MatrixXd sk = f.block(Eigen::Index(i)) * f.block(Eigen::Index(j)).transpose();
      se += (sk - exact).diagonal().squaredNorm();
      norm += exact.diagonal().squaredNorm();
    }
  CHECK(std::sqrt(se / norm) < 0.1);
}

TEST_CASE("last-layer features times the output layer are the network's output") {
  const DhChain robot = default_robot();
  Rng rng(9);
  const Eigen::MatrixXd Q = sample_configurations(robot, 300, rng);
  const Model m = plain_model(Activation::Relu, rng, Q);
  const BlockFeatures f = last_layer_features(m, Q, 2);
  REQUIRE(f.rows_per_candidate == 1);
  REQUIRE(f.dimension() == 13);
  const int L = m.net.num_layers() - 1;
  Eigen::MatrixXd Wb(7, 13);
  Wb << m.net.W(L).cast<double>(), m.net.b(L).cast<double>();
  const Eigen::MatrixXd Y = Wb * f.Phi.transpose();
  const Eigen::MatrixXf ref = m.predict_standardized(m.standardize_inputs(Q));
  CHECK((Y - ref.cast<double>()).cwiseAbs().maxCoeff() <
        1e-4 * std::max(1.0, Y.cwiseAbs().maxCoeff()));
  CHECK(last_layer_features(m, Q, 1).Phi == f.Phi);
}

TEST_CASE("network features reject a zero sketch dimension and other shapes") {
  GradientSketchOptions o;
  o.dimension = 0;
  CHECK_THROWS_AS(validate(o), ConfigError);
  CHECK_THROWS_WITH_AS(GradientSketch(MlpConfig{}, o), doctest::Contains("dimension"), ConfigError);
  const DhChain robot = default_robot();
  Rng rng(1);
  const Eigen::MatrixXd Q = sample_configurations(robot, 10, rng);
  const Model m = plain_model(Activation::Relu, rng, Q);
  const GradientSketch other(MlpConfig{{7, 8, 7}});
  CHECK_THROWS_AS(other.features(m, Q), ConfigError);
  CHECK_THROWS_AS(GradientSketch(m.net.config()).features(m, Q.topRows(5)), ConfigError);
  CHECK_THROWS_AS(GradientSketch(m.net.config()).physical_features(m, Q, 0.1, 0.001), ConfigError);
}
