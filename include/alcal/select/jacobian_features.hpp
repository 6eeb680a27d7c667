#pragma once
// Block features of DH identification (the `jacobian` feature map): a pose's 6 × r block
// Φ(q) = Σ^{-1/2} J(q) B, with J(q) the pose Jacobian with respect to the identified DH
// parameters at the current estimate (position rows [mm], rotation-vector rows [rad]),
// Σ^{-1/2} = 1/σ of the measurement noise per row, and B an orthonormal basis (P × r)
// of the identifiable parameter combinations. Then A = Σ ΦᵀΦ is the information of the
// linearized identification and A⁻¹ the covariance of the parameters in B's coordinates.
#include <Eigen/Core>

#include "alcal/kinematics/dh_chain.hpp"
#include "alcal/kinematics/dh_identification.hpp"
#include "alcal/select/block_features.hpp"

namespace alcal {

struct JacobianFeatureOptions {
  // Noise per axis of a measured pose; a row's weight is 1/σ. Both must be > 0.
  double position_sigma_mm = 0.1;
  double rotation_sigma_rad = 0.05 * 3.14159265358979323846 / 180;
  bool include_fixed_links = true;  // as the identification in calibration
  // Directions whose singular value in the stacked Jacobian of the basis sample is below
  // cutoff · σ_max are unidentifiable and left out of B.
  double singular_cutoff = 1e-8;
};
void validate(const JacobianFeatureOptions& o);  // throws ConfigError naming the field

class JacobianFeatures {
 public:
  // Linearizes at `chain`; the identifiable subspace is that of the stacked weighted
  // Jacobians of `basis_configurations` (dof × m, m ≥ 1).
  JacobianFeatures(const DhChain& chain, const Eigen::MatrixXd& basis_configurations,
                   const JacobianFeatureOptions& options = {});

  const DhChain& chain() const { return chain_; }
  const std::vector<DhParameter>& parameters() const { return params_; }
  const Eigen::MatrixXd& basis() const { return B_; }  // P × r
  Eigen::Index rank() const { return B_.cols(); }

  // The 6 × r block of configuration q (weighted rows).
  Eigen::MatrixXd block(const double* q) const;
  // The blocks of configurations Q (dof × N); OpenMP over configurations.
  BlockFeatures features(const Eigen::MatrixXd& Q, int threads = 1) const;
  // Unweighted position rows J_pos(q) B [mm per unit of B's coordinates] (3 × r).
  Eigen::MatrixXd position_rows(const double* q) const;

 private:
  DhChain chain_;
  JacobianFeatureOptions o_;
  std::vector<DhParameter> params_;
  Eigen::MatrixXd B_;
};

// The linearized identification's prediction of the mean position error [mm] on test
// configurations Qtest (dof × T) after measuring the configurations Qmeasured: each test
// pose's error is N(0, J_pos B A⁻¹ Bᵀ J_posᵀ) with A = Σ_measured ΦᵀΦ; its expected norm is
// averaged over a fixed set of standard normal draws (the same for every call). Also the
// rms: sqrt(mean trace).
struct LinearizedError {
  double mean_position_mm = 0;
  double rms_position_mm = 0;
};
LinearizedError predicted_position_error(const JacobianFeatures& features,
                                         const Eigen::MatrixXd& Qmeasured,
                                         const Eigen::MatrixXd& Qtest, int threads = 1);

}  // namespace alcal
