#include "alcal/opt/nlopt_direct.hpp"

#include <nlopt.h>

#include "alcal/core/error.hpp"

namespace alcal {
namespace {
struct Closure {
  const Objective* f;
  Eigen::VectorXd x;
  long evals = 0;
};
double trampoline(unsigned n, const double* x, double*, void* data) {
  auto* c = static_cast<Closure*>(data);
  c->x = Eigen::Map<const Eigen::VectorXd>(x, n);
  ++c->evals;
  return (*c->f)(c->x);
}
}  // namespace

DirectResult nlopt_direct_minimize(const Objective& f, const Eigen::VectorXd& lower,
                                   const Eigen::VectorXd& upper, const DirectOptions& o) {
  validate(o);
  const unsigned n = static_cast<unsigned>(lower.size());
  nlopt_opt opt =
      nlopt_create(o.mode == DirectMode::Jones ? NLOPT_GN_ORIG_DIRECT : NLOPT_GN_ORIG_DIRECT_L, n);
  if (!opt) throw ConfigError("nlopt: cannot create the optimizer");
  Closure c{&f, Eigen::VectorXd(n)};
  nlopt_set_lower_bounds(opt, lower.data());
  nlopt_set_upper_bounds(opt, upper.data());
  nlopt_set_min_objective(opt, trampoline, &c);
  nlopt_set_param(opt, "magic_eps", o.epsilon);
  nlopt_set_param(opt, "magic_eps_abs", o.epsilon_abs);
  if (o.max_evaluations > 0) nlopt_set_maxeval(opt, static_cast<int>(o.max_evaluations));
  if (o.max_seconds > 0) nlopt_set_maxtime(opt, o.max_seconds);
  if (o.target_value > -std::numeric_limits<double>::infinity())
    nlopt_set_stopval(opt, o.target_value);
  Eigen::VectorXd x = (lower + upper) / 2;
  double fx = 0;
  const nlopt_result r = nlopt_optimize(opt, x.data(), &fx);
  nlopt_destroy(opt);
  DirectResult out;
  out.x = x;
  out.f = fx;
  out.evaluations = c.evals;
  out.why = r == NLOPT_MAXEVAL_REACHED   ? StopReason::EvaluationBudget
            : r == NLOPT_MAXTIME_REACHED ? StopReason::TimeBudget
            : r == NLOPT_STOPVAL_REACHED ? StopReason::TargetReached
                                         : StopReason::NoRectangleLeft;
  if (r < 0) throw ConfigError("nlopt: DIRECT failed with code " + std::to_string(int(r)));
  return out;
}

}  // namespace alcal
