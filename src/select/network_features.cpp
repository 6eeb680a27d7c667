#include "alcal/select/network_features.hpp"

#include <cmath>
#include <string>

#include "alcal/core/error.hpp"
#include "alcal/core/rng.hpp"

namespace alcal {

namespace {

// Fixed configuration chunks: the same products for any thread count.
constexpr Eigen::Index kFeatureChunk = 128;

// The network's forward pass in double for the columns of X (standardized inputs):
// acts[l] is the input of layer l, deriv[l] the derivative of hidden layer l's activation.
struct Forward {
  std::vector<Eigen::MatrixXd> acts, deriv;
};

Forward forward(const Mlp<float>& net, const Eigen::MatrixXd& X) {
  Forward f;
  const int L = net.num_layers();
  f.acts.push_back(X);
  for (int l = 0; l < L; ++l) {
    Eigen::MatrixXd Z = net.W(l).cast<double>() * f.acts.back();
    Z.colwise() += net.b(l).cast<double>();
    if (l == L - 1) {
      f.acts.push_back(std::move(Z));
      break;
    }
    if (net.config().activation == Activation::Relu) {
      f.deriv.push_back((Z.array() > 0).cast<double>().matrix());
      f.acts.push_back(Z.cwiseMax(0.0));
    } else {
      Eigen::MatrixXd A = Z.array().tanh().matrix();
      f.deriv.push_back((1.0 - A.array().square()).matrix());
      f.acts.push_back(std::move(A));
    }
  }
  return f;
}

void check_joints(const Model& m, const Eigen::MatrixXd& Q) {
  if (Q.rows() != m.joints())
    throw ConfigError("network features: configurations have " + std::to_string(Q.rows()) +
                      " joints, the model " + std::to_string(m.joints()));
}

// Checked by the callers before any parallel region.
Eigen::MatrixXd standardized_inputs(const Model& m, const Eigen::MatrixXd& Q) {
  return m.input.apply(m.input_features(Q));
}

// The back-propagated gradients of every output: deltas[l] is out_l × (n·k), column
// s·k + o the gradient of output o of sample s at layer l's output.
std::vector<Eigen::MatrixXd> deltas(const Mlp<float>& net, const Forward& f) {
  const int L = net.num_layers();
  const Eigen::Index k = net.output_size(), n = f.acts.front().cols();
  std::vector<Eigen::MatrixXd> d(static_cast<std::size_t>(L));
  Eigen::MatrixXd& top = d[std::size_t(L - 1)];
  top = Eigen::MatrixXd::Zero(k, n * k);
  for (Eigen::Index s = 0; s < n; ++s) top.middleCols(s * k, k).setIdentity();
  for (int l = L - 1; l > 0; --l) {
    Eigen::MatrixXd D = net.W(l).cast<double>().transpose() * d[std::size_t(l)];
    const Eigen::MatrixXd& g = f.deriv[std::size_t(l - 1)];
    for (Eigen::Index s = 0; s < n; ++s)
      D.middleCols(s * k, k).array().colwise() *= g.col(s).array();
    d[std::size_t(l - 1)] = std::move(D);
  }
  return d;
}

}  // namespace

void validate(const GradientSketchOptions& o) {
  if (o.dimension < 1)
    throw ConfigError("GradientSketchOptions::dimension = " + std::to_string(o.dimension) +
                      "; must be >= 1");
}

Eigen::MatrixXd network_output_gradients(const Model& m, const double* q) {
  const Eigen::MatrixXd X = standardized_inputs(
      m, Eigen::Map<const Eigen::MatrixXd>(q, m.joints(), 1));  // joints() by construction
  const Forward f = forward(m.net, X);
  const std::vector<Eigen::MatrixXd> d = deltas(m.net, f);
  const Eigen::Index k = m.net.output_size();
  Eigen::MatrixXd G(k, m.net.num_params());
  Eigen::Index offset = 0;
  for (int l = 0; l < m.net.num_layers(); ++l) {
    const Eigen::VectorXd& a = f.acts[std::size_t(l)].col(0);
    const Eigen::MatrixXd& D = d[std::size_t(l)];  // out × k
    const Eigen::Index out = D.rows(), in = a.size();
    for (Eigen::Index o = 0; o < k; ++o) {
      for (Eigen::Index c = 0; c < in; ++c)
        G.row(o).segment(offset + c * out, out) = a[c] * D.col(o).transpose();
      G.row(o).segment(offset + in * out, out) = D.col(o).transpose();
    }
    offset += in * out + out;
  }
  return G;
}

GradientSketch::GradientSketch(const MlpConfig& net, const GradientSketchOptions& o)
    : sizes_(net.sizes), p_(o.dimension) {
  validate(o);
  Rng rng(o.seed);
  auto gaussian = [&](Eigen::Index r) {
    Eigen::MatrixXd M(r, p_);
    for (Eigen::Index i = 0; i < M.size(); ++i) M.data()[i] = rng.normal();
    return M;
  };
  for (std::size_t l = 0; l + 1 < sizes_.size(); ++l) {
    R1_.push_back(gaussian(sizes_[l] + 1));
    R2_.push_back(gaussian(sizes_[l + 1]));
  }
}

Eigen::MatrixXd GradientSketch::sketch_chunk(const Model& m, const Eigen::MatrixXd& Q) const {
  const Forward f = forward(m.net, standardized_inputs(m, Q));
  const std::vector<Eigen::MatrixXd> d = deltas(m.net, f);
  const Eigen::Index k = m.net.output_size(), n = Q.cols();
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(p_, n * k);  // column s·k + o: φ_o(x_s)
  for (std::size_t l = 0; l < R1_.size(); ++l) {
    const Eigen::MatrixXd& a = f.acts[l];
    Eigen::MatrixXd S1 = R1_[l].topRows(a.rows()).transpose() * a;  // p × n
    S1.colwise() += R1_[l].row(a.rows()).transpose();               // the bias's constant 1
    const Eigen::MatrixXd S2 = R2_[l].transpose() * d[l];           // p × n·k
    for (Eigen::Index s = 0; s < n; ++s)
      S.middleCols(s * k, k).array() +=
          S2.middleCols(s * k, k).array().colwise() * S1.col(s).array();
  }
  return S.transpose() / std::sqrt(double(p_));
}

BlockFeatures GradientSketch::features(const Model& m, const Eigen::MatrixXd& Q,
                                       int threads) const {
  if (m.net.config().sizes != sizes_)
    throw ConfigError("gradient sketch: made for another network shape");
  check_joints(m, Q);
  BlockFeatures f;
  const Eigen::Index k = m.net.output_size(), n = Q.cols();
  f.rows_per_candidate = k;
  f.Phi.resize(n * k, p_);
  const Eigen::Index chunks = (n + kFeatureChunk - 1) / kFeatureChunk;
  (void)threads;  // unused without OpenMP
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
  for (Eigen::Index c = 0; c < chunks; ++c) {
    const Eigen::Index lo = c * kFeatureChunk, hi = std::min(n, lo + kFeatureChunk);
    f.Phi.middleRows(lo * k, (hi - lo) * k) = sketch_chunk(m, Q.middleCols(lo, hi - lo));
  }
  return f;
}

BlockFeatures GradientSketch::physical_features(const Model& m, const Eigen::MatrixXd& Q,
                                                double sigma_pos, double sigma_rot,
                                                int threads) const {
  if (!m.base || m.net.output_size() != 7)
    throw ConfigError("physical gradient features need a hybrid model (7 correction outputs)");
  const BlockFeatures g = features(m, Q, threads);
  BlockFeatures f;
  f.rows_per_candidate = 6;
  f.Phi.resize(6 * Q.cols(), p_);
  const Eigen::VectorXd& sd = m.output.std;
  const Eigen::MatrixXd Y =
      m.output.invert(forward(m.net, standardized_inputs(m, Q)).acts.back());  // raw corrections
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
  for (Eigen::Index i = 0; i < Q.cols(); ++i) {
    const auto G = g.block(i);
    auto F = f.block(i);
    for (int r = 0; r < 3; ++r) F.row(r) = sd[r] / sigma_pos * G.row(r);
    // The correction quaternion (qw, v) turns the base pose by about 2 v / qw (body frame,
    // small v); its change is 2 (dv / qw - v dqw / qw²). The Jacobian's rotation rows are
    // in the world frame.
    const double qw = Y(3, i);
    Eigen::MatrixXd body(3, p_);
    for (int r = 0; r < 3; ++r)
      body.row(r) = 2 / sigma_rot *
                    (sd[4 + r] / qw * G.row(4 + r) - Y(4 + r, i) * sd[3] / (qw * qw) * G.row(3));
    F.bottomRows(3) = m.base->forward(Q.col(i).data()).R * body;
  }
  return f;
}

BlockFeatures last_layer_features(const Model& m, const Eigen::MatrixXd& Q, int threads) {
  const std::vector<int>& sizes = m.net.config().sizes;
  if (sizes.size() < 3) throw ConfigError("last-layer features: the network has no hidden layer");
  check_joints(m, Q);
  const Eigen::Index h = sizes[sizes.size() - 2], n = Q.cols();
  BlockFeatures f;
  f.rows_per_candidate = 1;
  f.Phi.resize(n, h + 1);
  const Eigen::Index chunks = (n + kFeatureChunk - 1) / kFeatureChunk;
  (void)threads;  // unused without OpenMP
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
  for (Eigen::Index c = 0; c < chunks; ++c) {
    const Eigen::Index lo = c * kFeatureChunk, hi = std::min(n, lo + kFeatureChunk);
    const Forward fw = forward(m.net, standardized_inputs(m, Q.middleCols(lo, hi - lo)));
    const Eigen::MatrixXd& a = fw.acts[fw.acts.size() - 2];
    f.Phi.block(lo, 0, hi - lo, h) = a.transpose();
    f.Phi.block(lo, h, hi - lo, 1).setOnes();
  }
  return f;
}

}  // namespace alcal
