#pragma once
// Per-dimension standardization (thesis Eq. 4.5–4.6): z = (x - mean) / std, with
// mean and std fitted on a set of samples (thesis: 1000 random labeled samples).
#include <Eigen/Core>

namespace alcal {

struct Standardizer {
  Eigen::VectorXd mean;  // size d
  Eigen::VectorXd std;   // size d, > 0

  // Fits on the columns of X (d × n, n >= 2); a constant dimension gets std 1.
  static Standardizer fit(const Eigen::MatrixXd& X);
  int size() const { return static_cast<int>(mean.size()); }
  Eigen::MatrixXd apply(const Eigen::MatrixXd& X) const;   // standardize columns
  Eigen::MatrixXd invert(const Eigen::MatrixXd& Z) const;  // back to raw units
};

}  // namespace alcal
