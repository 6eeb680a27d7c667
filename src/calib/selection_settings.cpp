#include "alcal/calib/selection_settings.hpp"

#include <cmath>

#include "alcal/core/error.hpp"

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
  const bool design = is_design_method(s.method);
  if (!design && s.design.features != FeatureMap::Auto)
    fail("design.features", to_string(s.design.features),
         "only maxdet, bait and lcmd use features");
  if (!design && s.design.exchange)
    fail("design.exchange", "true", "only maxdet and bait have an exchange pass");
  if (s.method == Method::Lcmd && s.design.exchange)
    fail("design.exchange", "true", "lcmd has no exchange pass (maxdet and bait have)");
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
