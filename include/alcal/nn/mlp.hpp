#pragma once
// A multilayer perceptron written by hand in Eigen (thesis §3.2.1, §4.2.2): fully
// connected layers, ReLU (or tanh) hidden activations, linear output, inverted
// dropout after each hidden layer, and backpropagation. Templated on the scalar so
// that training runs in float and the gradient check in double.
//
// Layout: a batch is a matrix with one column per sample (features × batch). All
// parameters live in one contiguous vector (W_0, b_0, W_1, b_1, ...; each W
// out × in, column-major), so Adam updates them in one vectorized pass.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "alcal/core/rng.hpp"
#include "alcal/nn/adam.hpp"

namespace alcal {

enum class Activation : std::uint8_t { Relu = 0, Tanh = 1 };
enum class LossKind : std::uint8_t { L1 = 0, Mse = 1, Huber = 2 };

struct MlpConfig {
  std::vector<int> sizes = {7, 256, 128, 64, 7};  // thesis Table 4.3 ("56" is a typo for 64)
  Activation activation = Activation::Relu;
  double dropout = 0.5;  // probability to drop a hidden unit (thesis: 0.5)
};
void validate(const MlpConfig& c);  // throws ConfigError

// Which dropout masks a forward pass uses: unit u of hidden layer l of the sample
// with id s in pass `pass` is kept iff counter_hash(key, pass, s, l) bits say so.
// The mask therefore depends only on (key, pass, sample, layer, unit): the same for
// any thread count and any blocking of the batch.
struct DropoutKey {
  std::uint64_t key = 0;
  std::uint64_t pass = 0;
};

template <class S>
class MlpWorkspace;

template <class S>
class Mlp {
 public:
  using Matrix = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  using MatrixMap = Eigen::Map<Matrix>;
  using ConstMatrixMap = Eigen::Map<const Matrix>;
  using VectorMap = Eigen::Map<Vector>;
  using ConstVectorMap = Eigen::Map<const Vector>;

  // Seeded PyTorch-style initialization: W and b uniform in ±1/sqrt(fan_in)
  // (kaiming_uniform with a = sqrt(5)), drawn layer by layer, W column-major then b.
  Mlp(const MlpConfig& config, Rng& rng);
  // Parameters given (e.g. loaded from a file); size must be num_params(config).
  Mlp(const MlpConfig& config, Vector params);

  static Eigen::Index num_params(const std::vector<int>& sizes);
  const MlpConfig& config() const { return config_; }
  int num_layers() const { return static_cast<int>(config_.sizes.size()) - 1; }
  int input_size() const { return config_.sizes.front(); }
  int output_size() const { return config_.sizes.back(); }
  Eigen::Index num_params() const { return params_.size(); }
  Vector& params() { return params_; }
  const Vector& params() const { return params_; }
  ConstMatrixMap W(int l) const;  // layer l weights, sizes[l+1] × sizes[l]
  ConstVectorMap b(int l) const;  // layer l bias, sizes[l+1]

  // Inference without dropout for the columns of X (inputs × n, n <= ws capacity)
  // into Y (outputs × n). Allocation-free.
  void predict(const S* X, Eigen::Index n, S* Y, MlpWorkspace<S>& ws) const;

  // Forward pass with dropout masks (key != nullptr) or without, for the columns of X
  // whose sample ids are `ids` (size n; nullptr = 0..n-1). Output into ws.output().
  void forward(const S* X, Eigen::Index n, const DropoutKey* key, const std::uint64_t* ids,
               MlpWorkspace<S>& ws) const;

  // Forward + loss + backward on a mini-batch: returns the loss (mean over outputs and
  // batch) and writes dL/dparams into grad (size num_params()). Allocation-free.
  S loss_and_gradient(const S* X, const S* T, Eigen::Index n, LossKind loss, const DropoutKey* key,
                      const std::uint64_t* ids, S* grad, MlpWorkspace<S>& ws) const;

  // One training step: forward, loss, backward and an Adam update, with each block of
  // weight gradients applied while it is in cache. With threads > 1 the blocks are
  // shared among threads; every block is computed the same way by whichever thread
  // takes it, so the parameters are bitwise equal for any thread count. Returns the
  // loss; grad is scratch (size num_params()). Allocation-free.
  S train_step(const S* X, const S* T, Eigen::Index n, LossKind loss, const DropoutKey* key,
               const std::uint64_t* ids, Adam<S>& adam, double lr, S* grad, MlpWorkspace<S>& ws,
               int threads = 1);

  // The phases of loss_and_gradient and train_step, public for the phase benchmarks
  // (bench/nn_bench.cpp), called in this order on one workspace: the forward pass with
  // the activations' derivatives, the loss and dL/dY (returns the loss); the deltas of
  // every hidden layer; the gradient of every weight and bias into grad.
  S forward_loss(const S* X, const S* T, Eigen::Index n, LossKind loss, const DropoutKey* key,
                 const std::uint64_t* ids, MlpWorkspace<S>& ws) const;
  void backward_deltas(Eigen::Index n, MlpWorkspace<S>& ws) const;
  void weight_gradients(const S* X, Eigen::Index n, S* grad, MlpWorkspace<S>& ws) const;

 private:
  // The forward pass; `derivatives`: also the activations' derivatives (for backprop).
  void forward_pass(const S* X, Eigen::Index n, const DropoutKey* key, const std::uint64_t* ids,
                    MlpWorkspace<S>& ws, bool derivatives) const;
  // The forward pass of a ReLU network of floats through the micro-kernels (kernel_gemm).
  void kernel_forward(const S* X, Eigen::Index n, const DropoutKey* key, const std::uint64_t* ids,
                      MlpWorkspace<S>& ws, bool derivatives) const;
  // dL/dW_l for columns [c0, c1) of layer l (c0 = c1 = -1: the bias) into grad.
  void weight_gradient(const S* X, Eigen::Index n, int l, Eigen::Index c0, Eigen::Index c1, S* grad,
                       MlpWorkspace<S>& ws) const;
  void layout();
  MlpConfig config_;
  Vector params_;
  std::vector<Eigen::Index> w_offset_, b_offset_;
  // train_step's blocks: (layer, first column, end column); column -1 is the bias.
  struct Block {
    int layer;
    Eigen::Index c0, c1;
  };
  std::vector<Block> blocks_;
};

// Scratch space for batches of up to `capacity` samples, allocated once.
template <class S>
class MlpWorkspace {
 public:
  using Matrix = typename Mlp<S>::Matrix;
  MlpWorkspace(const Mlp<S>& net, Eigen::Index capacity);
  Eigen::Index capacity() const { return capacity_; }
  // The output of the last forward pass: outputs × n (n of that pass).
  auto output(Eigen::Index n) { return act_.back().leftCols(n); }

 private:
  friend class Mlp<S>;
  Eigen::Index capacity_;
  std::vector<Matrix> act_;    // act_[l]: input of layer l (act_[0] = the batch), last = output
  std::vector<Matrix> deriv_;  // deriv_[l]: d act_[l+1] / d z for hidden layer l (mask included)
  std::vector<Matrix> delta_;  // backprop scratch, per layer output
  std::vector<std::uint64_t> bits_;
  std::vector<std::uint64_t> column_hash_;  // the micro-kernels' dropout stream per column
  std::vector<Matrix> transposed_;          // W_l^T, packed once per step for the deltas
};

// The loss of predictions P against targets T (outputs × n), mean over all entries.
template <class S>
S loss_value(const Eigen::Ref<const typename Mlp<S>::Matrix>& P,
             const Eigen::Ref<const typename Mlp<S>::Matrix>& T, LossKind loss);

extern template class Mlp<float>;
extern template class Mlp<double>;
extern template class MlpWorkspace<float>;
extern template class MlpWorkspace<double>;

}  // namespace alcal
