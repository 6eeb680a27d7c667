#pragma once
// Query-synthesis active learning (thesis §3.2.4, §4.5.2): each of the k new
// configurations is synthesized by maximizing the selector's utility over the whole
// joint box with DIRECT (Eq. 3.32), instead of being chosen from a pool.
//   Random — uniform in the box.
//   GSx    — u(θ) = min over T ∪ B of ||θ - θ_r||                       (Eq. 3.37)
//   iGS    — u(θ) = min over T ∪ B of ||θ - θ_r|| · ||y_r - f(θ)||      (Eq. 3.40)
//   McD    — u(θ) = summed std of T stochastic passes at θ, with the dropout masks
//            fixed for that query, so DIRECT sees a deterministic function (Eq. 3.42).
//   MaxDet, BAIT — u(θ) = the design gain of measuring θ next (greedy_design.hpp), on
//            jacobian features at the current estimate; a seeded uniform sample of the box
//            stands in for the pool (identifiable subspace, ridge scale, BAIT's target).
// GSx and iGS pick the first point at random when T ∪ B is empty (thesis §4.3).
#include <functional>

#include "alcal/opt/direct.hpp"
#include "alcal/select/selector.hpp"

namespace alcal {

// A box minimizer with DIRECT's interface: ours, or NLopt's through alcal_nlopt.
using BoxMinimizer = std::function<DirectResult(const Objective&, const Eigen::VectorXd&,
                                                const Eigen::VectorXd&, const DirectOptions&)>;

struct QueryOptions {
  Method method = Method::Gsx;
  DirectOptions direct;         // max_evaluations per pick
  BoxMinimizer minimizer;       // empty: direct_minimize
  Eigen::VectorXd input_scale;  // as SelectorOptions::input_scale
  int mc_passes = kMcPasses;
  double movement_penalty = 0;  // as SelectorOptions::movement_penalty
  DesignSettings design;        // maxdet, bait
};

// Synthesizes k configurations in the box [lower, upper] (size dof, [rad]). iGS labels
// each pick at once through inputs.labeler (pool index -1). Selection::indices are -1.
Selection synthesize_queries(const QueryOptions& options, const Eigen::VectorXd& lower,
                             const Eigen::VectorXd& upper, const SelectionInputs& inputs,
                             Eigen::Index k, Rng& rng);

}  // namespace alcal
