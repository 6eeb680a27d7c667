#pragma once
// Classical kinematic calibration: identify corrections of the DH parameters from
// measured poses by Levenberg–Marquardt on position and orientation residuals, with the
// analytic pose Jacobian. Unidentifiable parameter combinations (e.g. a link offset that
// the next joint's offset can absorb) are handled by a truncated SVD; the rank is reported.
#include <vector>

#include <Eigen/Core>

#include "alcal/kinematics/dh_chain.hpp"

namespace alcal {

// Which parameters are identified: a, d, alpha, offset of every active link (the
// default), optionally of the fixed links too.
struct IdentificationOptions {
  bool include_fixed_links = false;
  double position_weight = 1.0;      // per mm
  double orientation_weight = 100.0; // per rad (1 mrad weighs like 0.1 mm)
  int max_iterations = 50;
  double tolerance = 1e-12;          // stop when the step's norm falls below this
  double singular_cutoff = 1e-9;     // singular values below cutoff·σ_max are dropped
};

struct IdentificationResult {
  DhChain chain;          // the identified robot
  int rank = 0;           // identifiable combinations among the parameters
  int parameters = 0;
  int iterations = 0;
  double rms_position_mm = 0;    // residuals after identification
  double rms_orientation_rad = 0;
};

// Indices (link, kind 0..3 = a, d, alpha, offset) of the identified parameters.
struct DhParameter {
  int link, kind;
};
std::vector<DhParameter> identified_parameters(const DhChain& chain, const IdentificationOptions& o);

// The 6 × P Jacobian of the end-effector pose at q (position [mm] rows 0–2, rotation
// [rad] rows 3–5, world frame) with respect to `params` (a, d [mm]; alpha, offset [rad]).
Eigen::MatrixXd pose_jacobian(const DhChain& chain, const double* q, const std::vector<DhParameter>& params);

// Identifies from measured poses Y (7 × N: x,y,z,qw,qx,qy,qz) at configurations Q
// (dof × N [rad]), starting from `nominal`.
IdentificationResult identify_dh(const DhChain& nominal, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& Y,
                                 const IdentificationOptions& options = {});

}  // namespace alcal
