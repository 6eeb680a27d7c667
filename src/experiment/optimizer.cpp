#include "alcal/experiment/optimizer.hpp"

#include "alcal/core/error.hpp"
#ifdef ALCAL_HAVE_NLOPT
#include "alcal/opt/nlopt_direct.hpp"
#endif

namespace alcal {

BoxMinimizer minimizer_by_name(const std::string& name, DirectMode& mode) {
  const bool nlopt = name.starts_with("nlopt-orig-");
  const std::string variant = nlopt ? name.substr(11) : name;
  if (variant != "direct" && variant != "direct-l")
    throw ConfigError("optimizer: unknown value '" + name +
                      "' (valid: direct, direct-l, nlopt-orig-direct, nlopt-orig-direct-l)");
  mode = variant == "direct" ? DirectMode::Jones : DirectMode::LocallyBiased;
  if (!nlopt) return direct_minimize;
#ifdef ALCAL_HAVE_NLOPT
  return nlopt_direct_minimize;
#else
  throw ConfigError("optimizer " + name + ": this alcal was built without NLopt (ALCAL_NLOPT=OFF)");
#endif
}

}  // namespace alcal
