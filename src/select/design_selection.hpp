#pragma once
// maxdet and bait in pool and query mode (selector.hpp, query_selector.hpp): features of
// the candidates at the current estimate, then the greedy design of greedy_design.hpp.
#include "alcal/select/query_selector.hpp"
#include "alcal/select/selector.hpp"

namespace alcal {

Selection select_by_design(const SelectorOptions& options, Pool& pool,
                           const SelectionInputs& inputs, Eigen::Index k, Rng& rng);
Selection synthesize_by_design(const QueryOptions& options, const BoxMinimizer& minimize,
                               const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                               const SelectionInputs& inputs, Eigen::Index k, Rng& rng);

}  // namespace alcal
