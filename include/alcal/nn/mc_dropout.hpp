#pragma once
// Monte-Carlo dropout (Gal & Ghahramani 2016; thesis §3.2.4.C, Eq. 3.42): T stochastic
// forward passes with dropout on, then per sample and output the mean and the unbiased
// standard deviation. Pass t of sample id s uses DropoutKey{key, t} with id s, so the
// result is the same for any thread count and any blocking.
#include <Eigen/Core>
#include <cstdint>

#include "alcal/nn/mlp.hpp"

namespace alcal {

// McD's number of stochastic passes T (thesis §4.3): the one default of every T.
inline constexpr int kMcPasses = 25;

struct McDropoutOptions {
  int passes = kMcPasses;  // T
  std::uint64_t key = 0;   // dropout stream
  int threads = 1;
};

// X: standardized inputs (inputs × N). ids: sample ids (size N), nullptr = 0..N-1.
// mean, std: outputs × N (resized). std uses 1/(T-1).
void mc_dropout(const Mlp<float>& net, const Eigen::MatrixXf& X, const McDropoutOptions& options,
                Eigen::MatrixXf& mean, Eigen::MatrixXf& std, const std::uint64_t* ids = nullptr);

// The McD utility of each column of X: the sum over outputs of the MC std (size N).
Eigen::VectorXf mc_dropout_uncertainty(const Mlp<float>& net, const Eigen::MatrixXf& X,
                                       const McDropoutOptions& options,
                                       const std::uint64_t* ids = nullptr);

}  // namespace alcal
