#include "alcal/nn/mc_dropout.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "alcal/core/error.hpp"

namespace alcal {

void mc_dropout(const Mlp<float>& net, const Eigen::MatrixXf& X, const McDropoutOptions& o,
                Eigen::MatrixXf& mean, Eigen::MatrixXf& std, const std::uint64_t* ids) {
  if (o.passes < 2)
    throw ConfigError("McDropoutOptions::passes = " + std::to_string(o.passes) + "; must be >= 2");
  if (X.rows() != net.input_size())
    throw ConfigError("mc_dropout: inputs have " + std::to_string(X.rows()) +
                      " rows, the network expects " + std::to_string(net.input_size()));
  const Eigen::Index N = X.cols(), out = net.output_size(), T = o.passes;
  mean.resize(out, N);
  std.resize(out, N);
  // Fixed blocks of samples (not per-thread ranges): the same arithmetic for every
  // thread count. 256 columns keep the GEMMs efficient and the T outputs in cache.
  constexpr Eigen::Index block = 256;
  const Eigen::Index blocks = (N + block - 1) / block;
#pragma omp parallel num_threads(o.threads) if (o.threads > 1)
  {
    MlpWorkspace<float> ws(net, block);
    Eigen::MatrixXf outs(out, block * T);
    std::vector<std::uint64_t> block_ids(block);
#pragma omp for schedule(static)
    for (Eigen::Index bi = 0; bi < blocks; ++bi) {
      const Eigen::Index c0 = bi * block, n = std::min(block, N - c0);
      for (Eigen::Index j = 0; j < n; ++j)
        block_ids[std::size_t(j)] = ids ? ids[c0 + j] : std::uint64_t(c0 + j);
      for (Eigen::Index t = 0; t < T; ++t) {
        const DropoutKey key{o.key, std::uint64_t(t)};
        net.forward(X.col(c0).data(), n, &key, block_ids.data(), ws);
        outs.middleCols(t * n, n) = ws.output(n);
      }
      for (Eigen::Index j = 0; j < n; ++j)
        for (Eigen::Index r = 0; r < out; ++r) {
          double s = 0;
          for (Eigen::Index t = 0; t < T; ++t) s += outs(r, t * n + j);
          const double m = s / double(T);
          double ss = 0;
          for (Eigen::Index t = 0; t < T; ++t) {
            const double d = outs(r, t * n + j) - m;
            ss += d * d;
          }
          mean(r, c0 + j) = float(m);
          std(r, c0 + j) = float(std::sqrt(ss / double(T - 1)));
        }
    }
  }
}

Eigen::VectorXf mc_dropout_uncertainty(const Mlp<float>& net, const Eigen::MatrixXf& X,
                                       const McDropoutOptions& o, const std::uint64_t* ids) {
  Eigen::MatrixXf mean, std;
  mc_dropout(net, X, o, mean, std, ids);
  return std.colwise().sum().transpose();
}

}  // namespace alcal
