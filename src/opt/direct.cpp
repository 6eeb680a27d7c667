#include "alcal/opt/direct.hpp"

#include <cmath>
#include <stdexcept>

#include "alcal/core/error.hpp"

namespace alcal {

std::string to_string(StopReason why) {
  switch (why) {
    case StopReason::EvaluationBudget: return "evaluation budget";
    case StopReason::IterationBudget: return "iteration budget";
    case StopReason::TimeBudget: return "time budget";
    case StopReason::TargetReached: return "target value reached";
    case StopReason::NoRectangleLeft: return "no rectangle left to divide";
  }
  return "?";
}

void validate(const DirectOptions& o) {
  if (!(o.epsilon >= 0 && std::isfinite(o.epsilon)))
    throw ConfigError("DirectOptions::epsilon = " + std::to_string(o.epsilon) + "; must be >= 0");
  if (!(o.epsilon_abs >= 0 && std::isfinite(o.epsilon_abs)))
    throw ConfigError("DirectOptions::epsilon_abs = " + std::to_string(o.epsilon_abs) + "; must be >= 0");
  if (!(o.max_seconds >= 0))
    throw ConfigError("DirectOptions::max_seconds = " + std::to_string(o.max_seconds) + "; must be >= 0");
  if (o.max_evaluations <= 0 && o.max_iterations <= 0 && o.max_seconds <= 0 &&
      o.target_value == -std::numeric_limits<double>::infinity())
    throw ConfigError("DirectOptions: no stopping rule (set max_evaluations, max_iterations, max_seconds or target_value)");
}

DirectResult direct_minimize(const Objective&, const Eigen::VectorXd&, const Eigen::VectorXd&,
                             const DirectOptions&) {
  throw std::logic_error("direct_minimize: not implemented yet");
}

}  // namespace alcal
