#pragma once
// How a calibration chooses the configurations it measures: the selector, pool or query
// synthesis, and the settings of each. The defaults are the thesis's (§4.5) but for the
// selector: auto, the model-robust design (docs/selectors.md has the study behind it).
#include <string>

#include "alcal/opt/direct.hpp"
#include "alcal/select/query_selector.hpp"
#include "alcal/select/selector.hpp"

namespace alcal {

// Pool: pick from random candidates. Query: synthesize each pick with DIRECT over the box.
enum class SelectionMode { Pool, Query };
SelectionMode selection_mode_from_string(const std::string& name);  // "pool", "query"
std::string to_string(SelectionMode m);

inline constexpr Eigen::Index kPoolSize = 20000;  // the thesis's larger pool

// DIRECT's budget per synthesized pick (query mode).
struct QueryBudget {
  long evaluations = kQueryEvaluations;
  double seconds = 0;      // > 0: a time budget instead (the thesis: 1 s; not reproducible)
  BoxMinimizer minimizer;  // empty: our DIRECT
  DirectMode direct_mode = DirectMode::Jones;
};
void validate(const QueryBudget& q);  // throws FieldError naming the member

struct SelectionSettings {
  Method method = Method::Auto;
  SelectionMode mode = SelectionMode::Pool;
  Eigen::Index pool_size = kPoolSize;   // pool mode (thesis: 10000 or 20000)
  bool normalize_inputs = false;        // distances on joints scaled to their range
  Eigen::Index diverse_candidates = 0;  // mcd-diverse: m (0: 5·batch)
  double uncertainty_weight = 1.0;      // mcd-diverse: w
  double movement_penalty = 0;  // cost-sensitive selection λ (SelectorOptions::movement_penalty)
  // maxdet, bait and lcmd: features and criterion settings. Their jacobian features
  // linearize the identified DH model with rows weighted by 1/σ of the measurement noise.
  DesignSettings design;
  bool route_batches = false;  // measure each batch along a short route, not in pick order
  QueryBudget query;           // query mode
};
// Throws FieldError naming the member ("design.ridge", "pool_size", ...).
void validate(const SelectionSettings& s);

}  // namespace alcal
