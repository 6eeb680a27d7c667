#include "alcal/data/standardizer.hpp"

#include <cmath>

#include "alcal/core/error.hpp"

namespace alcal {

Standardizer Standardizer::fit(const Eigen::MatrixXd& X) {
  if (X.cols() < 2)
    throw ConfigError("Standardizer::fit: needs at least 2 samples, got " +
                      std::to_string(X.cols()));
  Standardizer s;
  s.mean = X.rowwise().mean();
  // Unbiased std, as torch.std does.
  s.std = ((X.colwise() - s.mean).array().square().rowwise().sum() / double(X.cols() - 1)).sqrt();
  for (Eigen::Index i = 0; i < s.std.size(); ++i)
    if (!(s.std[i] > 1e-12)) s.std[i] = 1.0;
  return s;
}

Eigen::MatrixXd Standardizer::apply(const Eigen::MatrixXd& X) const {
  return ((X.colwise() - mean).array().colwise() / std.array()).matrix();
}

Eigen::MatrixXd Standardizer::invert(const Eigen::MatrixXd& Z) const {
  return ((Z.array().colwise() * std.array()).matrix().colwise() + mean);
}

}  // namespace alcal
