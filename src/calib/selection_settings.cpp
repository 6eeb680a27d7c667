#include "alcal/calib/selection_settings.hpp"

#include <cmath>

#include "alcal/core/error.hpp"
#include "alcal/select/method_registry.hpp"

namespace alcal {

SelectionMode selection_mode_from_string(const std::string& name) {
  if (name == "pool") return SelectionMode::Pool;
  if (name == "query") return SelectionMode::Query;
  throw ConfigError("unknown value '" + name + "' (valid: pool, query)");
}

std::string to_string(SelectionMode m) { return m == SelectionMode::Query ? "query" : "pool"; }

void validate(const QueryBudget& q) {
  if (q.evaluations < 1 && !(q.seconds > 0))
    throw FieldError("evaluations",
                     " = " + std::to_string(q.evaluations) + "; must be >= 1 (or set seconds)");
  if (!(q.seconds >= 0 && std::isfinite(q.seconds)))
    throw FieldError("seconds", " = " + std::to_string(q.seconds) + "; must be >= 0");
}

void validate(const SelectionSettings& s) {
  auto fail = [](const std::string& field, const std::string& value, const std::string& why) {
    throw FieldError(field, " = " + value + "; " + why);
  };
  const MethodInfo& info = method_info(s.method);
  const bool design = info.design;
  if ((!design || info.own_features) && s.design.features != FeatureMap::Auto) {
    const std::string names =  // the methods that take a feature map
        method_names_where([](const MethodInfo& m) { return m.design && !m.own_features; });
    fail("design.features", to_string(s.design.features),
         info.own_features ? std::string(info.name) + " chooses its own features; only " + names +
                                 " take a feature map"
                           : "only " + names + " use features");
  }
  if (!info.exchange && s.design.exchange)
    fail("design.exchange", "true",
         std::string(info.name) + " has no exchange pass (" +
             method_names_where([](const MethodInfo& m) { return m.exchange; }) + " have)");
  if (s.mode == SelectionMode::Query && !info.query)
    fail("method", info.name,
         "a pool-mode selector (query mode synthesizes one point at a time); in query mode "
         "use one of " +
             method_names_where([](const MethodInfo& m) { return m.query; }));
  if (design) validate_member("design", [&] { validate(s.design); });
  if (s.diverse_candidates < 0)
    fail("diverse_candidates", std::to_string(s.diverse_candidates), "must be >= 0");
  if (!(s.uncertainty_weight >= 0))
    fail("uncertainty_weight", std::to_string(s.uncertainty_weight), "must be >= 0");
  if (!(s.movement_penalty >= 0))
    fail("movement_penalty", std::to_string(s.movement_penalty), "must be >= 0");
  if (s.mode == SelectionMode::Pool && s.pool_size < 1)
    fail("pool_size", std::to_string(s.pool_size), "must be >= 1");
  if (s.mode == SelectionMode::Query) validate_member("query", [&] { validate(s.query); });
}

}  // namespace alcal
