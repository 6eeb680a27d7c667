#include "alcal/nn/adam.hpp"

#include <cmath>
#include <string>

#include "alcal/core/error.hpp"

namespace alcal {

void validate(const AdamOptions& o) {
  if (!(o.learning_rate > 0 && std::isfinite(o.learning_rate)))
    throw ConfigError("AdamOptions::learning_rate = " + std::to_string(o.learning_rate) + "; must be > 0");
  if (!(o.beta1 >= 0 && o.beta1 < 1))
    throw ConfigError("AdamOptions::beta1 = " + std::to_string(o.beta1) + "; must be in [0,1)");
  if (!(o.beta2 >= 0 && o.beta2 < 1))
    throw ConfigError("AdamOptions::beta2 = " + std::to_string(o.beta2) + "; must be in [0,1)");
  if (!(o.eps > 0)) throw ConfigError("AdamOptions::eps = " + std::to_string(o.eps) + "; must be > 0");
}

template <class S>
Adam<S>::Adam(Eigen::Index n, AdamOptions options) : o_(options), m_(Vector::Zero(n)), v_(Vector::Zero(n)) {
  validate(o_);
}

template <class S>
void Adam<S>::reset() {
  m_.setZero();
  v_.setZero();
  t_ = 0;
}

template <class S>
void Adam<S>::step(S* params, const S* grad, double lr) {
  ++t_;
  const double alpha = lr > 0 ? lr : o_.learning_rate;
  const double bc1 = 1 - std::pow(o_.beta1, double(t_));
  const double bc2 = 1 - std::pow(o_.beta2, double(t_));
  const Eigen::Index n = m_.size();
  // One fused pass over parameters, gradient and both moments (instead of three Eigen
  // statements, three passes): the step is bound by memory traffic and sqrt/div.
  // Plain loops without FMA contraction: the same bits whatever the vector width.
  S* __restrict p = params;
  const S* __restrict g = grad;
  S* __restrict m = m_.data();
  S* __restrict v = v_.data();
  const S b1 = S(o_.beta1), b2 = S(o_.beta2), c1 = S(1) - b1, c2 = S(1) - b2;
  const S step_size = S(alpha / bc1), eps = S(o_.eps);
  if (o_.eps_inside_sqrt) {
    const S inv_bc2 = S(1 / bc2);
    for (Eigen::Index i = 0; i < n; ++i) {
      const S mi = b1 * m[i] + c1 * g[i];
      const S vi = b2 * v[i] + c2 * (g[i] * g[i]);
      m[i] = mi;
      v[i] = vi;
      p[i] -= step_size * mi / std::sqrt(vi * inv_bc2 + eps);
    }
  } else {
    const S inv_sqrt_bc2 = S(1 / std::sqrt(bc2));
    for (Eigen::Index i = 0; i < n; ++i) {
      const S mi = b1 * m[i] + c1 * g[i];
      const S vi = b2 * v[i] + c2 * (g[i] * g[i]);
      m[i] = mi;
      v[i] = vi;
      p[i] -= step_size * mi / (std::sqrt(vi) * inv_sqrt_bc2 + eps);
    }
  }
}

template class Adam<float>;
template class Adam<double>;

}  // namespace alcal
