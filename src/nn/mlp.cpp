#include "alcal/nn/mlp.hpp"

#include <cmath>
#include <string>
#include <type_traits>

#include "alcal/core/error.hpp"
#include "alcal/nn/activation.hpp"
#include "alcal/nn/micro_kernel.hpp"

namespace alcal {

void validate(const MlpConfig& c) {
  if (c.sizes.size() < 2)
    throw ConfigError("MlpConfig::sizes: needs at least an input and an output size");
  for (std::size_t i = 0; i < c.sizes.size(); ++i)
    if (c.sizes[i] < 1 || c.sizes[i] > 65536)
      throw ConfigError("MlpConfig::sizes[" + std::to_string(i) +
                        "] = " + std::to_string(c.sizes[i]) + "; must be in [1, 65536]");
  if (!(c.dropout >= 0 && c.dropout < 1))
    throw ConfigError("MlpConfig::dropout = " + std::to_string(c.dropout) + "; must be in [0, 1)");
  if (c.activation != Activation::Relu && c.activation != Activation::Tanh)
    throw ConfigError("MlpConfig::activation: unknown value");
}

template <class S>
Eigen::Index Mlp<S>::num_params(const std::vector<int>& sizes) {
  Eigen::Index n = 0;
  for (std::size_t l = 0; l + 1 < sizes.size(); ++l)
    n += Eigen::Index(sizes[l + 1]) * (sizes[l] + 1);
  return n;
}

template <class S>
void Mlp<S>::layout() {
  Eigen::Index off = 0;
  for (int l = 0; l < num_layers(); ++l) {
    w_offset_.push_back(off);
    off += Eigen::Index(config_.sizes[l + 1]) * config_.sizes[l];
    b_offset_.push_back(off);
    off += config_.sizes[l + 1];
  }
  // Blocks of about 8K weights (32 KB: gradient, weights and moments stay in L2),
  // whole columns each so that a block is a contiguous parameter range.
  for (int l = num_layers() - 1; l >= 0; --l) {
    const Eigen::Index rows = config_.sizes[l + 1], cols = config_.sizes[l];
    const Eigen::Index per = std::max<Eigen::Index>(1, 8192 / rows);
    for (Eigen::Index c = 0; c < cols; c += per) blocks_.push_back({l, c, std::min(cols, c + per)});
    blocks_.push_back({l, -1, -1});
  }
}

template <class S>
Mlp<S>::Mlp(const MlpConfig& config, Rng& rng) : config_(config) {
  validate(config_);
  params_.resize(num_params(config_.sizes));
  layout();
  for (int l = 0; l < num_layers(); ++l) {
    const double bound = 1.0 / std::sqrt(double(config_.sizes[l]));
    const Eigen::Index nw = Eigen::Index(config_.sizes[l + 1]) * config_.sizes[l];
    for (Eigen::Index i = 0; i < nw + config_.sizes[l + 1]; ++i)
      params_[w_offset_[l] + i] = static_cast<S>(rng.uniform(-bound, bound));
  }
}

template <class S>
Mlp<S>::Mlp(const MlpConfig& config, Vector params) : config_(config), params_(std::move(params)) {
  validate(config_);
  if (params_.size() != num_params(config_.sizes))
    throw ConfigError("Mlp: expected " + std::to_string(num_params(config_.sizes)) +
                      " parameters, got " + std::to_string(params_.size()));
  layout();
}

template <class S>
typename Mlp<S>::ConstMatrixMap Mlp<S>::W(int l) const {
  return ConstMatrixMap(params_.data() + w_offset_[l], config_.sizes[l + 1], config_.sizes[l]);
}

template <class S>
typename Mlp<S>::ConstVectorMap Mlp<S>::b(int l) const {
  return ConstVectorMap(params_.data() + b_offset_[l], config_.sizes[l + 1]);
}

template <class S>
MlpWorkspace<S>::MlpWorkspace(const Mlp<S>& net, Eigen::Index capacity) : capacity_(capacity) {
  const auto& s = net.config().sizes;
  act_.resize(s.size());
  deriv_.resize(s.size() - 2);
  delta_.resize(s.size() - 1);
  for (std::size_t l = 1; l < s.size(); ++l) {
    act_[l].resize(s[l], capacity);
    delta_[l - 1].resize(s[l], capacity);
    if (l + 1 < s.size()) deriv_[l - 1].resize(s[l], capacity);
  }
  int widest = 0;
  for (int v : s) widest = std::max(widest, v);
  bits_.resize(std::size_t(widest + 1) / 2);
  if (std::is_same_v<S, float>) {  // the buffers of the kernels (kernel_vectorized())
    column_hash_.resize(std::size_t(capacity));
    transposed_.resize(s.size() - 1);
    for (std::size_t l = 1; l + 1 < s.size(); ++l) transposed_[l].resize(s[l], s[l + 1]);
  }
}

namespace {

// Bias, activation and dropout in one pass over a hidden layer's pre-activations Z
// (in place: Z becomes the activations); D receives the derivative times the mask.
template <class S, class ZBlock, class DBlock, class BVec>
void hidden_epilogue(ZBlock&& Z, DBlock&& D, const BVec& b, Activation act, const DropoutKey* key,
                     const std::uint64_t* ids, int layer, double p,
                     std::vector<std::uint64_t>& bits) {
  const Eigen::Index h = Z.rows();
  const S keep_scale = static_cast<S>(1.0 / (1.0 - p));
  // Keep a unit iff its 32 random bits are >= p·2^32.
  const auto threshold = static_cast<std::uint32_t>(std::min(p * 4294967296.0, 4294967295.0));
  for (Eigen::Index c = 0; c < Z.cols(); ++c) {
    S* z = Z.col(c).data();
    S* d = D.col(c).data();
    if (key && p > 0) {
      const std::uint64_t id = ids ? ids[c] : std::uint64_t(c);
      const std::uint64_t base = counter_hash(key->key, key->pass, id, std::uint64_t(layer));
      const Eigen::Index pairs = (h + 1) / 2;
      for (Eigen::Index u = 0; u < pairs; ++u) bits[u] = mix64(base + std::uint64_t(u));
      const auto* r32 = reinterpret_cast<const std::uint32_t*>(bits.data());
      if (act == Activation::Relu) {
        for (Eigen::Index u = 0; u < h; ++u) {
          const S v = z[u] + b[u];
          const S m = r32[u] >= threshold ? keep_scale : S(0);
          const S g = v > S(0) ? m : S(0);
          d[u] = g;
          z[u] = v * g;
        }
      } else {
        for (Eigen::Index u = 0; u < h; ++u) {
          const S a = tanh_unit(z[u] + b[u]);
          const S m = r32[u] >= threshold ? keep_scale : S(0);
          d[u] = (S(1) - a * a) * m;
          z[u] = a * m;
        }
      }
    } else if (act == Activation::Relu) {
      for (Eigen::Index u = 0; u < h; ++u) {
        const S v = z[u] + b[u];
        d[u] = v > S(0) ? S(1) : S(0);
        z[u] = v > S(0) ? v : S(0);
      }
    } else {
      for (Eigen::Index u = 0; u < h; ++u) {
        const S a = tanh_unit(z[u] + b[u]);
        d[u] = S(1) - a * a;
        z[u] = a;
      }
    }
  }
}

}  // namespace

template <class S>
void Mlp<S>::kernel_forward(const S* X, Eigen::Index n, const DropoutKey* key,
                            const std::uint64_t* ids, MlpWorkspace<S>& ws, bool derivatives) const {
  if constexpr (std::is_same_v<S, float>) {
    const int L = num_layers();
    const double p = config_.dropout;
    const bool drop = key && p > 0;
    for (int l = 0; l < L; ++l) {
      const int in = config_.sizes[l], out = config_.sizes[l + 1];
      KernelEpilogue e;
      e.bias = params_.data() + b_offset_[l];
      if (l + 1 < L && config_.activation == Activation::Tanh) {
        // tanh is not in the kernel's registers: the product, then bias, tanh, mask and
        // derivative in one vectorized pass over the (cache-resident) block.
        kernel_gemm(out, int(n), in, params_.data() + w_offset_[l], out,
                    l == 0 ? X : ws.act_[l].data(), 1, in, ws.act_[l + 1].data(), out);
        hidden_epilogue<S>(ws.act_[l + 1].leftCols(n), ws.deriv_[l].leftCols(n), b(l),
                           config_.activation, key, ids, l, p, ws.bits_);
        continue;
      }
      if (l + 1 < L) {
        e.relu = true;
        if (derivatives) e.deriv = ws.deriv_[l].data();
        if (drop) {
          for (Eigen::Index c = 0; c < n; ++c)
            ws.column_hash_[std::size_t(c)] = counter_hash(
                key->key, key->pass, ids ? ids[c] : std::uint64_t(c), std::uint64_t(l));
          e.column_hash = ws.column_hash_.data();
          e.threshold = static_cast<std::uint32_t>(std::min(p * 4294967296.0, 4294967295.0));
          e.keep_scale = static_cast<float>(1.0 / (1.0 - p));
        }
      }
      kernel_gemm(out, int(n), in, params_.data() + w_offset_[l], out,
                  l == 0 ? X : ws.act_[l].data(), 1, in, ws.act_[l + 1].data(), out, e);
    }
  }
}

template <class S>
void Mlp<S>::forward(const S* X, Eigen::Index n, const DropoutKey* key, const std::uint64_t* ids,
                     MlpWorkspace<S>& ws) const {
  forward_pass(X, n, key, ids, ws, false);
}

template <class S>
void Mlp<S>::forward_pass(const S* X, Eigen::Index n, const DropoutKey* key,
                          const std::uint64_t* ids, MlpWorkspace<S>& ws, bool derivatives) const {
  ALCAL_ASSERT(n <= ws.capacity_);
  // The micro-kernels where the instruction set has vector tiles (float networks);
  // elsewhere Eigen's products, whose bits the generic variant's recorded outputs pin.
  if (std::is_same_v<S, float> && kernel_vectorized()) {
    kernel_forward(X, n, key, ids, ws, derivatives);
    return;
  }
  const int L = num_layers();
  for (int l = 0; l < L; ++l) {
    auto Z = ws.act_[l + 1].leftCols(n);
    if (l == 0)
      Z.noalias() = W(0) * ConstMatrixMap(X, input_size(), n);
    else
      Z.noalias() = W(l) * ws.act_[l].leftCols(n);
    if (l + 1 == L)
      Z.colwise() += b(l);
    else
      hidden_epilogue<S>(Z, ws.deriv_[l].leftCols(n), b(l), config_.activation, key, ids, l,
                         config_.dropout, ws.bits_);
  }
}

template <class S>
void Mlp<S>::predict(const S* X, Eigen::Index n, S* Y, MlpWorkspace<S>& ws) const {
  forward(X, n, nullptr, nullptr, ws);
  MatrixMap(Y, output_size(), n) = ws.output(n);
}

template <class S>
S loss_value(const Eigen::Ref<const typename Mlp<S>::Matrix>& P,
             const Eigen::Ref<const typename Mlp<S>::Matrix>& T, LossKind loss) {
  const auto r = (P - T).array();
  const S count = S(P.size());
  switch (loss) {
    case LossKind::L1:
      return r.abs().sum() / count;
    case LossKind::Mse:
      return r.square().sum() / count;
    case LossKind::Huber:
      return (r.abs() < S(1)).select(S(0.5) * r.square(), r.abs() - S(0.5)).sum() / count;
  }
  return S(0);
}

template <class S>
S Mlp<S>::forward_loss(const S* X, const S* T, Eigen::Index n, LossKind loss, const DropoutKey* key,
                       const std::uint64_t* ids, MlpWorkspace<S>& ws) const {
  forward_pass(X, n, key, ids, ws, true);
  const int L = num_layers();
  const auto Y = ws.act_[L].leftCols(n);
  const ConstMatrixMap Tm(T, output_size(), n);
  auto G = ws.delta_[L - 1].leftCols(n);
  const S inv = S(1) / S(Y.size());
  S value = 0;
  // dL/dY for the mean loss.
  switch (loss) {
    case LossKind::L1:
      value = (Y - Tm).array().abs().sum() * inv;
      G = (Y - Tm).array().sign() * inv;  // sign(0) = 0
      break;
    case LossKind::Mse:
      value = (Y - Tm).array().square().sum() * inv;
      G = (Y - Tm) * (S(2) * inv);
      break;
    case LossKind::Huber:
      value = loss_value<S>(Y, Tm, loss);
      G = (Y - Tm).array().max(S(-1)).min(S(1)) * inv;
      break;
  }
  return value;
}

template <class S>
void Mlp<S>::backward_deltas(Eigen::Index n, MlpWorkspace<S>& ws) const {
  const int L = num_layers();
  if constexpr (std::is_same_v<S, float>) {
    if (kernel_vectorized()) {
      // W_l^T packed (contiguous columns for the kernel), the product and the derivative
      // (of any activation, stored by the forward pass) in one pass.
      for (int l = L - 1; l > 0; --l) {
        const int in = config_.sizes[l], out = config_.sizes[l + 1];
        kernel_transpose(out, in, params_.data() + w_offset_[l], out, ws.transposed_[l].data(), in);
        KernelEpilogue e;
        e.multiply = ws.deriv_[l - 1].data();
        kernel_gemm(in, int(n), out, ws.transposed_[l].data(), in, ws.delta_[l].data(), 1, out,
                    ws.delta_[l - 1].data(), in, e);
      }
      return;
    }
  }
  for (int l = L - 1; l > 0; --l) {
    auto Gp = ws.delta_[l - 1].leftCols(n);
    Gp.noalias() = W(l).transpose() * ws.delta_[l].leftCols(n);
    Gp.array() *= ws.deriv_[l - 1].leftCols(n).array();
  }
}

template <class S>
void Mlp<S>::weight_gradients(const S* X, Eigen::Index n, S* grad, MlpWorkspace<S>& ws) const {
  for (int l = 0; l < num_layers(); ++l) {
    weight_gradient(X, n, l, 0, config_.sizes[l], grad, ws);
    weight_gradient(X, n, l, -1, -1, grad, ws);
  }
}

template <class S>
void Mlp<S>::weight_gradient(const S* X, Eigen::Index n, int l, Eigen::Index c0, Eigen::Index c1,
                             S* grad, MlpWorkspace<S>& ws) const {
  const auto Gl = ws.delta_[l].leftCols(n);
  const Eigen::Index rows = config_.sizes[l + 1];
  if (c0 < 0) {
    VectorMap(grad + b_offset_[l], rows) = Gl.rowwise().sum();
    return;
  }
  if constexpr (std::is_same_v<S, float>) {
    if (kernel_vectorized()) {
      // gW = G · A^T: A's rows [c0, c1) as the kernel's transposed operand.
      const S* A = l == 0 ? X : ws.act_[l].data();
      kernel_gemm(int(rows), int(c1 - c0), int(n), Gl.data(), rows, A + c0, config_.sizes[l], 1,
                  grad + w_offset_[l] + c0 * rows, rows);
      return;
    }
  }
  MatrixMap gW(grad + w_offset_[l] + c0 * rows, rows, c1 - c0);
  if (l == 0)
    gW.noalias() = Gl * ConstMatrixMap(X, input_size(), n).middleRows(c0, c1 - c0).transpose();
  else
    gW.noalias() = Gl * ws.act_[l].leftCols(n).middleRows(c0, c1 - c0).transpose();
}

template <class S>
S Mlp<S>::loss_and_gradient(const S* X, const S* T, Eigen::Index n, LossKind loss,
                            const DropoutKey* key, const std::uint64_t* ids, S* grad,
                            MlpWorkspace<S>& ws) const {
  const S value = forward_loss(X, T, n, loss, key, ids, ws);
  backward_deltas(n, ws);
  weight_gradients(X, n, grad, ws);
  return value;
}

template <class S>
S Mlp<S>::train_step(const S* X, const S* T, Eigen::Index n, LossKind loss, const DropoutKey* key,
                     const std::uint64_t* ids, Adam<S>& adam, double lr, S* grad,
                     MlpWorkspace<S>& ws, int threads) {
  const S value = forward_loss(X, T, n, loss, key, ids, ws);
  backward_deltas(n, ws);
  adam.begin_step(lr);
  const Eigen::Index count = Eigen::Index(blocks_.size());
  (void)threads;
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
  for (Eigen::Index i = 0; i < count; ++i) {
    const Block& b = blocks_[std::size_t(i)];
    weight_gradient(X, n, b.layer, b.c0, b.c1, grad, ws);
    const Eigen::Index rows = config_.sizes[b.layer + 1];
    const Eigen::Index begin = b.c0 < 0 ? b_offset_[b.layer] : w_offset_[b.layer] + b.c0 * rows;
    const Eigen::Index end =
        b.c0 < 0 ? b_offset_[b.layer] + rows : w_offset_[b.layer] + b.c1 * rows;
    adam.update(params_.data(), grad, begin, end);
  }
  return value;
}

template class Mlp<float>;
template class Mlp<double>;
template class MlpWorkspace<float>;
template class MlpWorkspace<double>;
template float loss_value<float>(const Eigen::Ref<const Mlp<float>::Matrix>&,
                                 const Eigen::Ref<const Mlp<float>::Matrix>&, LossKind);
template double loss_value<double>(const Eigen::Ref<const Mlp<double>::Matrix>&,
                                   const Eigen::Ref<const Mlp<double>::Matrix>&, LossKind);

}  // namespace alcal
