#include "alcal/kinematics/sampling.hpp"

namespace alcal {

Eigen::MatrixXd sample_configurations(const DhChain& chain, Eigen::Index n, Rng& rng) {
  Eigen::MatrixXd Q(chain.dof(), n);
  for (Eigen::Index c = 0; c < n; ++c)
    for (int j = 0; j < chain.dof(); ++j) Q(j, c) = rng.uniform(chain.lower()[j], chain.upper()[j]);
  return Q;
}

}  // namespace alcal
