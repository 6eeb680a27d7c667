#pragma once
// Block features of a network (the `grad` and `last` feature maps of the design
// selectors), computed in double from the model's float weights, without dropout, on the
// standardized inputs and outputs the network is trained on.
//
// grad: output o's gradient with respect to every weight and bias, g_o(x). For linear
//   layer l with input activation a_l (and a constant 1 for the bias) and back-propagated
//   gradient δ_l,o of output o at its output, that layer's part of g_o is δ_l,o [a_l; 1]ᵀ,
//   so the exact kernel is Σ_l (δ_l,o · δ'_l,o)([a_l; 1] · [a'_l; 1]). The sketch
//     φ_o(x) = Σ_l (R1_lᵀ [a_l; 1]) ⊙ (R2_lᵀ δ_l,o) / √p
//   with fixed seeded standard Gaussian R1_l, R2_l (one pair per layer) is unbiased for
//   that kernel: E[φ_o(x) · φ_o(x')] = g_o(x) · g_o(x'), with variance at most
//   9 ‖g_o(x)‖² ‖g_o(x')‖² / p (tested). A configuration's block has one row per output
//   (k = outputs), p columns.
// last: the last hidden layer's activations with a constant 1, one row (k = 1, p = width
//   + 1). The exact gradient kernel of the output layer alone is this kernel times the
//   identity over outputs, so a k-row block would only multiply every log det by k.
// physical: the hybrid model's correction gradients in the units of jacobian_features
//   (6 rows: position [mm] / σ_position, rotation vector [rad, world frame] / σ_rotation),
//   so they can stand beside the DH Jacobian in one block ([jacobian | grad]).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "alcal/model/model.hpp"
#include "alcal/select/block_features.hpp"

namespace alcal {

inline constexpr Eigen::Index kSketchDim = 512;

struct GradientSketchOptions {
  Eigen::Index dimension = kSketchDim;  // p, >= 1
  std::uint64_t seed = 0x5eedf00d;
};
void validate(const GradientSketchOptions& o);  // throws ConfigError naming the field

// The exact gradients of the network's standardized outputs with respect to its
// parameters at configuration q: outputs × num_params, columns in the parameter
// vector's order (W_0 column-major, b_0, W_1, b_1, ...). For tests and small networks.
Eigen::MatrixXd network_output_gradients(const Model& model, const double* q);

class GradientSketch {
 public:
  GradientSketch(const MlpConfig& network, const GradientSketchOptions& options = {});
  Eigen::Index dimension() const { return p_; }

  // The sketched gradient blocks (outputs × p) of configurations Q (joints × N); OpenMP
  // over fixed chunks of configurations, so the bytes do not depend on `threads`.
  BlockFeatures features(const Model& model, const Eigen::MatrixXd& Q, int threads = 1) const;
  // The same in the 6 physical rows of a hybrid model (see above); weights 1/σ.
  BlockFeatures physical_features(const Model& model, const Eigen::MatrixXd& Q,
                                  double position_sigma_mm, double rotation_sigma_rad,
                                  int threads = 1) const;

 private:
  // Rows: one per output, for the standardized outputs (p columns).
  Eigen::MatrixXd sketch_chunk(const Model& model, const Eigen::MatrixXd& Q) const;
  std::vector<int> sizes_;
  Eigen::Index p_;
  std::vector<Eigen::MatrixXd> R1_, R2_;  // per layer: (in + 1) × p and out × p
};

// The last hidden layer's activations and a constant 1 (k = 1) of configurations Q.
BlockFeatures last_layer_features(const Model& model, const Eigen::MatrixXd& Q, int threads = 1);

}  // namespace alcal
