#pragma once
// LCMD (largest-cluster maximum distance; Holzmüller et al. 2023, "-TP": the measured
// points are the first centres) on block features: the distance of two candidates is the
// Frobenius norm of their blocks' difference, ‖Φ_i − Φ_j‖_F, i.e. the kernel distance of
// k(x, x') = tr(Φ(x) Φ(x')ᵀ). Every candidate belongs to the cluster of its nearest
// centre; a cluster's size is the sum of its members' squared distances to the centre.
// Each pick is the member farthest from its centre in the largest cluster, and becomes a
// centre. With no centres yet, all candidates form one cluster around the origin (the
// first pick is the candidate of largest norm).
// Adding a centre costs O(N k p); the initial centres one product of the candidates with
// the centres (O(N m k p)). Ties go to the lowest index, so every thread count picks the
// same.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "alcal/select/block_features.hpp"

namespace alcal {

class Lcmd {
 public:
  // candidates: kept by reference (must outlive this; may have none, for query mode, but
  // must give k and p); centres: the measured blocks (same k and p; any count).
  Lcmd(const BlockFeatures& candidates, const BlockFeatures& centres, int threads = 1);

  // The candidate to pick next among those not `taken` (size N): the farthest member of
  // the largest cluster, each member valued at its squared distance minus
  // movement_penalty · ‖q_i − q_previous‖ when Q (dof × N) and previous are given.
  // -1 when no candidate is left.
  Eigen::Index next(const std::vector<std::uint8_t>& taken, double movement_penalty = 0,
                    const Eigen::MatrixXd* Q = nullptr,
                    const Eigen::VectorXd* previous = nullptr) const;
  // The cluster (centre index; -1 the origin's) of largest size among untaken candidates.
  Eigen::Index largest_cluster(const std::vector<std::uint8_t>& taken) const;
  // Adds candidate i as a centre; add_block adds any k × p block (query mode).
  void add(Eigen::Index i) { add_block(F_.block(i)); }
  void add_block(const Eigen::Ref<const Eigen::MatrixXd>& Phi);
  // A block's squared distance to its nearest centre and that centre (-1: origin).
  std::pair<double, Eigen::Index> nearest(const Eigen::Ref<const Eigen::MatrixXd>& Phi) const;

  const Eigen::VectorXd& distances() const { return d_; }  // squared, to the nearest centre
  const std::vector<Eigen::Index>& assignment() const { return nearest_; }
  Eigen::Index centres() const { return Eigen::Index(centres_.size()); }

 private:
  const BlockFeatures& F_;
  [[maybe_unused]] int threads_;  // read by the OpenMP loop only
  Eigen::Index k_, n_, p_;
  std::vector<BlockFeatures::Matrix> centres_;  // k × p each
  Eigen::VectorXd d_;
  std::vector<Eigen::Index> nearest_;
};

// The LCMD batch: `picks` candidates not in `taken`, each added as a centre; marks them.
std::vector<Eigen::Index> lcmd_picks(Lcmd& lcmd, std::vector<std::uint8_t>& taken,
                                     Eigen::Index picks, double movement_penalty = 0,
                                     const Eigen::MatrixXd* Q = nullptr,
                                     const Eigen::VectorXd* previous = nullptr);

}  // namespace alcal
