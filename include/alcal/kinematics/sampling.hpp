#pragma once
// Uniform sampling of joint configurations inside the limits (thesis §4.2.1).
#include <Eigen/Core>

#include "alcal/core/rng.hpp"
#include "alcal/kinematics/dh_chain.hpp"

namespace alcal {

// n configurations (dof × n, [rad]), each joint uniform in [min, max), drawn in
// column order, joint by joint, from `rng`: the same seed gives the same bytes.
Eigen::MatrixXd sample_configurations(const DhChain& chain, Eigen::Index n, Rng& rng);

}  // namespace alcal
