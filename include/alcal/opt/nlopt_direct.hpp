#pragma once
// NLopt's original DIRECT (Gablonsky's DIRECT 2.0 code: NLOPT_GN_ORIG_DIRECT and
// NLOPT_GN_ORIG_DIRECT_L) behind the same interface as ours: the test reference and
// an optional run-time backend. Note that NLopt checks its evaluation budget only at
// the end of an iteration, so it may overshoot max_evaluations.
#include "alcal/opt/direct.hpp"

namespace alcal {

DirectResult nlopt_direct_minimize(const Objective& f, const Eigen::VectorXd& lower,
                                   const Eigen::VectorXd& upper, const DirectOptions& options);

}  // namespace alcal
