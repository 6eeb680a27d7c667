#pragma once
// DIRECT global optimization (Jones, Perttunen & Stuckman 1993; thesis §4.3.2,
// Algorithm 4.1) with Gablonsky's conventions, those of DIRECT 2.0 and NLopt's
// NLOPT_GN_ORIG_DIRECT[_L]: unit-cube normalization (Eq. 4.7), division along all
// longest sides in the order of w_k (Eq. 4.11), potentially optimal rectangles from
// the lower-right convex hull (Eq. 4.8–4.9). Minimizes; negate a utility to maximize.
#include <Eigen/Core>
#include <functional>
#include <limits>
#include <string>

namespace alcal {

enum class DirectMode {
  Jones,          // size = half the diagonal; all rectangles tied with a group head divided
  LocallyBiased,  // Gablonsky's DIRECT-L: size = longest side; one rectangle per group
};

enum class StopReason {
  EvaluationBudget,  // max_evaluations reached (exactly, inside an iteration)
  IterationBudget,   // max_iterations completed
  TimeBudget,        // max_seconds elapsed (checked before every evaluation)
  TargetReached,     // best f <= target_value at the end of an iteration
  NoRectangleLeft,   // every rectangle is at the finest representable size
};
std::string to_string(StopReason why);

// DIRECT's evaluation budget for one synthesized query: reproducible, where the thesis
// stopped after 1 s of wall time. The one default of every query-mode budget.
inline constexpr long kQueryEvaluations = 2000;

struct DirectOptions {
  DirectMode mode = DirectMode::Jones;
  double epsilon = 1e-4;  // Jones's relative epsilon (Eq. 4.9)
  double epsilon_abs =
      0;  // absolute floor: f_j - K d_j <= min(f_min - eps|f_min|, f_min - eps_abs)
  long max_evaluations = kQueryEvaluations;  // <= 0: no limit
  long max_iterations = 0;                   // <= 0: no limit
  double max_seconds = 0;  // <= 0: no limit (not reproducible: prefer evaluations)
  double target_value = -std::numeric_limits<double>::infinity();  // stop once best f <= this
};
void validate(const DirectOptions& o);  // throws ConfigError

struct DirectResult {
  Eigen::VectorXd x;  // best point found, in the original box
  double f = std::numeric_limits<double>::infinity();
  long evaluations = 0;
  long iterations = 0;
  StopReason why = StopReason::EvaluationBudget;
};

// f: the objective at a point of the box (size n). It may return NaN or ±Inf: such
// points never become the optimum and their rectangles are kept out of the hull.
using Objective = std::function<double(const Eigen::VectorXd&)>;

// Minimizes f over [lower, upper] (size n each, lower < upper). Deterministic: the
// same inputs give the same sequence of evaluations.
DirectResult direct_minimize(const Objective& f, const Eigen::VectorXd& lower,
                             const Eigen::VectorXd& upper, const DirectOptions& options = {});

}  // namespace alcal
