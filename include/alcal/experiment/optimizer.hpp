#pragma once
// The DIRECT backends by name, as the command line, grid files and Python name them:
// direct | direct-l (ours), nlopt-orig-direct | nlopt-orig-direct-l (NLopt's, when built
// with it).
#include <string>

#include "alcal/select/query_selector.hpp"  // BoxMinimizer

namespace alcal {

// Sets `mode` (Jones or locally biased); throws ConfigError ("optimizer: ...") for an
// unknown name or an NLopt backend this build lacks.
BoxMinimizer minimizer_by_name(const std::string& name, DirectMode& mode);

}  // namespace alcal
