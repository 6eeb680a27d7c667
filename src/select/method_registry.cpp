#include "alcal/select/method_registry.hpp"

#include "alcal/core/error.hpp"

namespace alcal {

const std::vector<MethodInfo>& selection_methods() {
  static const std::vector<MethodInfo> table = {
      {Method::Random, "random", false, false, false, false, true, "uniformly at random"},
      {Method::Gsx, "gsx", false, false, false, false, true,
       "greedy sampling on the inputs: farthest from every measured configuration"},
      {Method::Igs, "igs", true, false, false, false, true,
       "improved greedy sampling: distances in inputs and outputs"},
      {Method::Mcd, "mcd", true, false, false, false, true,
       "Monte-Carlo dropout: the most uncertain"},
      {Method::McdDiverse, "mcd-diverse", true, false, false, false, false,
       "a non-redundant McD batch (pool mode)"},
      {Method::MaxDet, "maxdet", false, true, false, true, true,
       "D-optimal design on the model's features"},
      {Method::Bait, "bait", false, true, false, true, true,
       "I-optimal design: the mean predicted variance over the pool"},
      {Method::Lcmd, "lcmd", false, true, false, false, true,
       "largest-cluster maximum distance in feature space"},
      {Method::Auto, "auto", false, true, true, false, true,
       "model-robust: maxdet while the measured poses fit the kinematic model to the noise, "
       "else kernel herding (a batch that matches the pool's distribution)"},
  };
  return table;
}

const MethodInfo& method_info(Method m) {
  for (const MethodInfo& i : selection_methods())
    if (i.method == m) return i;
  throw ConfigError("unregistered selection method");
}

std::string method_names(const std::string& separator) {
  std::string s;
  for (const MethodInfo& i : selection_methods()) s += (s.empty() ? "" : separator) + i.name;
  return s;
}

std::string method_names_where(const std::function<bool(const MethodInfo&)>& keep) {
  std::string s;
  for (const MethodInfo& i : selection_methods())
    if (keep(i)) s += (s.empty() ? "" : ", ") + std::string(i.name);
  return s;
}

Method method_from_string(const std::string& name) {
  for (const MethodInfo& i : selection_methods())
    if (name == i.name) return i.method;
  throw ConfigError("unknown method '" + name + "' (valid: " + method_names() + ")");
}

std::string to_string(Method m) { return method_info(m).name; }

bool needs_model(Method m) { return method_info(m).needs_network; }
bool is_design_method(Method m) { return method_info(m).design; }

}  // namespace alcal
