#pragma once
// The one table of selection methods: each method's name, what it needs and supports,
// and its help text. Parsing, validation (settings, grids, the calibration loop), the
// CLI's help and Python's all read it; a new selector adds its row here.
#include <functional>
#include <string>
#include <vector>

#include "alcal/select/selector.hpp"

namespace alcal {

struct MethodInfo {
  Method method;
  const char* name;
  bool needs_network;  // predicts with or drops out of a network: model kinds mlp, hybrid
  bool design;         // values poses by features (DesignSettings apply)
  bool own_features;   // chooses its features itself (DesignSettings::features must be auto)
  bool exchange;       // has the exchange pass (DesignSettings::exchange)
  bool query;          // runs in query-synthesis mode too (else pool mode only)
  const char* help;
};

// Every method, in the order the help lists them.
const std::vector<MethodInfo>& selection_methods();
const MethodInfo& method_info(Method m);
// The names joined by `separator` ("random, gsx, ...").
std::string method_names(const std::string& separator = ", ");
// The names of the methods for which `keep` holds, joined by ", " (for messages).
std::string method_names_where(const std::function<bool(const MethodInfo&)>& keep);

}  // namespace alcal
