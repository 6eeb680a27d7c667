#pragma once
// Greedy optimal experiment design on block features (BlockFeatures): the state of a
// linear-Gaussian model whose information A = λI + Σ_measured Φᵀ Φ grows by Φ_iᵀ Φ_i with
// each measurement, and every candidate's value of being measured next.
//   maxdet (D-optimal): gain_i = log det(I_k + Φ_i A⁻¹ Φ_iᵀ) = log det(A + Φ_iᵀΦ_i) − log det A
//                       (matrix determinant lemma).
//   bait   (I-optimal): gain_i = tr[(I_k + Φ_i A⁻¹ Φ_iᵀ)⁻¹ Φ_i A⁻¹ W A⁻¹ Φ_iᵀ], the drop of the
//                       mean predicted variance tr(A⁻¹ W) of a target set with second moment W.
// After measuring j, A⁻¹ is updated by Woodbury and each candidate's k × k product
// Φ_i A⁻¹ Φ_iᵀ (bait: also its k × p block Φ_i A⁻¹ R, W = R Rᵀ) by a rank-k downdate:
// O(N k² p) per pick, never a p × p inverse per candidate.
#include <Eigen/Core>
#include <vector>

#include "alcal/select/block_features.hpp"

namespace alcal {

inline constexpr double kDesignRidge = 1e-3;

enum class DesignCriterion { MaxDet, Bait };

struct GreedyDesignOptions {
  DesignCriterion criterion = DesignCriterion::MaxDet;
  // Prior precision λ = ridge · (mean diagonal entry of one candidate's information
  // Φ_iᵀ Φ_i): relative, so the same value suits features in any units. Small: 1e-3
  // weighs like a thousandth of a measurement.
  double ridge = kDesignRidge;
  int threads = 1;
  // maxdet only: lazy greedy. A gain only falls as A grows (log det is submodular), so a
  // candidate's last computed gain bounds its current one, and a pick recomputes only the
  // candidates whose bound is above the best current gain (Minoux). add() then updates A⁻¹
  // and keeps its rank-k term; a recomputation applies the terms since the candidate's
  // last one (O(k² p) each) or, when more than p / k are due or p is small, forms
  // Φ_i A⁻¹ Φ_iᵀ anew (O(k p²)). gains() holds the bounds, and remove() is not available (a removal
  // raises gains): the exchange pass needs lazy = false.
  bool lazy = false;
};
void validate(const GreedyDesignOptions& o);  // throws ConfigError naming the field

// λ for `candidates` (the scale the relative ridge refers to).
double absolute_ridge(const BlockFeatures& candidates, double relative_ridge);

class GreedyDesign {
 public:
  // candidates: kept by reference (must outlive the design; may have no candidates, for
  // query mode, but must give k and p); measured_rows: m × p, every
  // feature row of the measurements made so far (m may be 0); target: the p × p second
  // moment W of bait's target set (mean of Φ_tᵀΦ_t), unused by maxdet.
  GreedyDesign(const GreedyDesignOptions& options, const BlockFeatures& candidates,
               const Eigen::MatrixXd& measured_rows, const Eigen::MatrixXd& target = {});

  // Every candidate's gain (measured or not: masking is the caller's); lazy: upper bounds.
  const Eigen::VectorXd& gains() const { return gains_; }
  bool lazy() const { return lazy_; }
  // Lazy designs: brings these candidates' gains in gains() up to date (in parallel when
  // the work pays for threads).
  void refresh(const std::vector<Eigen::Index>& candidates);
  // How many gains the lazy greedy recomputed so far (what laziness saves: bench/).
  Eigen::Index recomputed() const { return recomputed_; }
  // Adds measurement of candidate i to A and updates every gain.
  void add(Eigen::Index i) { add_block(F_.block(i)); }
  // The same for any k × p block (a synthesized configuration, query mode).
  void add_block(const Eigen::Ref<const Eigen::MatrixXd>& Phi);
  // Takes a measurement out of A again (the exchange pass): remove(i) undoes add(i).
  void remove(Eigen::Index i) { remove_block(F_.block(i)); }
  void remove_block(const Eigen::Ref<const Eigen::MatrixXd>& Phi);
  // The gain of measuring a block (k × p) next, computed directly: O(k p²).
  double gain_of_block(const Eigen::Ref<const Eigen::MatrixXd>& Phi) const;
  // A⁻¹, the posterior covariance of the parameters (unit noise).
  const Eigen::MatrixXd& covariance() const { return P_; }
  double ridge() const { return lambda_; }

 private:
  void refresh_gains(Eigen::Index lo, Eigen::Index hi);
  double bring_up_to_date(Eigen::Index i);  // lazy
  void update(const Eigen::Ref<const Eigen::MatrixXd>& Phi, double sign);

  GreedyDesignOptions o_;
  const BlockFeatures& F_;
  Eigen::Index k_, n_, p_;
  double lambda_;
  Eigen::MatrixXd W_;  // bait's target second moment
  Eigen::MatrixXd P_;  // A⁻¹
  Eigen::MatrixXd G_;  // k × (N·k): block i is Φ_i A⁻¹ Φ_iᵀ
  Eigen::MatrixXd R_;  // bait: W = R Rᵀ
  Eigen::MatrixXd E_;  // bait: (N·k) × p, block i is Φ_i A⁻¹ R
  Eigen::VectorXd gains_;
  bool lazy_ = false;
  // lazy: the rank-k terms of every update so far (update t: U_tᵀ = Φ_t A⁻¹ before it, k × p,
  // and M_t = sign · (I + sign Φ_t U_t)⁻¹, k × k), and how many of them each block of G_ has.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> U_history_;
  Eigen::MatrixXd M_history_;
  Eigen::Index updates_ = 0;
  std::vector<Eigen::Index> applied_;
  // lazy, small p: the Cholesky factor L of A⁻¹ (row-major, columns padded with zeros to
  // the kernel's vector width), for recomputations at half the cost of Φ_i A⁻¹ Φ_iᵀ.
  bool factored_ = false;
  Eigen::Index factored_at_ = -1;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> factor_;
  Eigen::Index recomputed_ = 0;
};

// The greedy batch: `picks` candidates not in `taken` (size N, 1 = unavailable), each
// maximizing gain − movement_penalty · ||q_i − q_previous|| (the penalty only when
// configurations Q (dof × N) and a previous configuration are given). Ties go to the
// lowest index. Marks the picks in `taken` and adds each to the design.
std::vector<Eigen::Index> greedy_picks(GreedyDesign& design, std::vector<std::uint8_t>& taken,
                                       Eigen::Index picks, double movement_penalty = 0,
                                       const Eigen::MatrixXd* Q = nullptr,
                                       const Eigen::VectorXd* previous = nullptr);

// The exchange pass (Fedorov, DETMAX): for each pick in turn, take it out of the design
// and put in the candidate of largest gain (the pick itself unless another gains more
// than it, by a relative 1e-12), until a whole pass swaps nothing or after max_passes.
// Each swap raises the criterion, so the pass ends. Updates picks and taken; returns the
// number of swaps. The movement penalty plays no part here.
Eigen::Index exchange_picks(GreedyDesign& design, std::vector<std::uint8_t>& taken,
                            std::vector<Eigen::Index>& picks, int max_passes = 5);

}  // namespace alcal
