#include "alcal/nn/adam.hpp"

#include <cmath>
#include <string>

#include "alcal/core/error.hpp"
#include "alcal/core/isa_loops.hpp"

namespace alcal {

void validate(const AdamOptions& o) {
  if (!(o.learning_rate > 0 && std::isfinite(o.learning_rate)))
    throw ConfigError("AdamOptions::learning_rate = " + std::to_string(o.learning_rate) +
                      "; must be > 0");
  if (!(o.beta1 >= 0 && o.beta1 < 1))
    throw ConfigError("AdamOptions::beta1 = " + std::to_string(o.beta1) + "; must be in [0,1)");
  if (!(o.beta2 >= 0 && o.beta2 < 1))
    throw ConfigError("AdamOptions::beta2 = " + std::to_string(o.beta2) + "; must be in [0,1)");
  if (!(o.eps > 0))
    throw ConfigError("AdamOptions::eps = " + std::to_string(o.eps) + "; must be > 0");
}

template <class S>
Adam<S>::Adam(Eigen::Index n, AdamOptions options)
    : o_(options), m_(Vector::Zero(n)), v_(Vector::Zero(n)) {
  validate(o_);
}

template <class S>
void Adam<S>::reset() {
  m_.setZero();
  v_.setZero();
  t_ = 0;
}

template <class S>
void Adam<S>::begin_step(double lr) {
  ++t_;
  const double alpha = lr > 0 ? lr : o_.learning_rate;
  const double bc1 = 1 - std::pow(o_.beta1, double(t_));
  const double bc2 = 1 - std::pow(o_.beta2, double(t_));
  step_size_ = S(alpha / bc1);
  inv_sqrt_bc2_ = S(1 / std::sqrt(bc2));
  inv_bc2_ = S(1 / bc2);
}

namespace {

// The update of n parameters, its arguments by value and its arrays distinct: inlined into
// each variant of run_for_isa, nothing in the loops is reloaded from memory a store could
// have changed.
template <class S>
ALCAL_INLINE inline void adam_update(Eigen::Index n, S* __restrict p, S* __restrict m,
                                     S* __restrict v, const S* __restrict g, S b1, S b2, S eps,
                                     S step, S inv_sqrt_bc2, S inv_bc2, bool eps_inside_sqrt) {
  const S c1 = S(1) - b1, c2 = S(1) - b2;
  // One pass over the four arrays (the update is bound by memory).
  if (eps_inside_sqrt)
    for (Eigen::Index i = 0; i < n; ++i) {
      const S mi = b1 * m[i] + c1 * g[i], vi = b2 * v[i] + c2 * (g[i] * g[i]);
      m[i] = mi;
      v[i] = vi;
      p[i] -= step * mi / std::sqrt(vi * inv_bc2 + eps);
    }
  else
    for (Eigen::Index i = 0; i < n; ++i) {
      const S mi = b1 * m[i] + c1 * g[i], vi = b2 * v[i] + c2 * (g[i] * g[i]);
      m[i] = mi;
      v[i] = vi;
      p[i] -= step * mi / (std::sqrt(vi) * inv_sqrt_bc2 + eps);
    }
}

}  // namespace

template <class S>
void Adam<S>::update(S* params, const S* grad, Eigen::Index begin, Eigen::Index end) {
  // Plain loops, vectorized for the active instruction set (core/isa_loops.hpp). Each
  // element's arithmetic is the same in the vector body and the remainder, so a range
  // gives the same bits however the ranges of one step are shared among threads.
  run_for_isa([&](auto) ALCAL_INLINE {
    adam_update<S>(end - begin, params + begin, m_.data() + begin, v_.data() + begin, grad + begin,
                   S(o_.beta1), S(o_.beta2), S(o_.eps), step_size_, inv_sqrt_bc2_, inv_bc2_,
                   o_.eps_inside_sqrt);
  });
}

template <class S>
void Adam<S>::step(S* params, const S* grad, double lr) {
  begin_step(lr);
  update(params, grad, 0, m_.size());
}

template class Adam<float>;
template class Adam<double>;

}  // namespace alcal
