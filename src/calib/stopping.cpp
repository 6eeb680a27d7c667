#include "alcal/calib/stopping.hpp"

#include <cmath>

#include "alcal/core/error.hpp"

namespace alcal {

void validate(const StoppingRules& r) {
  auto nonneg = [](double v, const char* field) {
    if (!(v >= 0 && std::isfinite(v)))
      throw FieldError(field, " = " + std::to_string(v) + "; must be >= 0");
  };
  nonneg(double(r.max_poses), "max_poses");
  nonneg(r.target_mm, "target_mm");
  nonneg(r.plateau_percent, "plateau_percent");
  nonneg(double(r.plateau_batches), "plateau_batches");
  nonneg(r.uncertainty_below, "uncertainty_below");
  if ((r.plateau_batches > 0) != (r.plateau_percent > 0))
    throw ConfigError("plateau_percent and plateau_batches go together (both > 0, or both 0)");
  if (r.validation_every < 2)
    throw ConfigError("validation_every = " + std::to_string(r.validation_every) +
                      "; must be >= 2");
}

std::string stopping_rule(const StoppingRules& r, long measured, const std::vector<double>& v,
                          double uncertainty) {
  if (r.max_poses > 0 && measured >= r.max_poses) return "budget";
  if (r.target_mm > 0 && !v.empty() && v.back() <= r.target_mm) return "target";
  if (r.plateau_batches > 0 && v.size() > std::size_t(r.plateau_batches)) {
    const double before = v[v.size() - 1 - std::size_t(r.plateau_batches)], now = v.back();
    if ((before - now) / before * 100.0 < r.plateau_percent) return "plateau";
  }
  if (r.uncertainty_below > 0 && uncertainty < r.uncertainty_below) return "uncertainty";
  return "";
}

}  // namespace alcal
