#include "alcal/nn/adam.hpp"

#include <cmath>
#include <string>

#include "alcal/core/error.hpp"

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

template <class S>
void Adam<S>::update(S* params, const S* grad, Eigen::Index begin, Eigen::Index end) {
  // Eigen array expressions (512-bit packets with AVX-512; GCC's own vectorizer stops at
  // 256 bits here). No FMA contraction: a range gives the same bits however the ranges
  // of one step are shared among threads.
  const Eigen::Index n = end - begin;
  using Array = Eigen::Array<S, Eigen::Dynamic, 1>;
  Eigen::Map<Array> p(params + begin, n), m(m_.data() + begin, n), v(v_.data() + begin, n);
  const Eigen::Map<const Array> g(grad + begin, n);
  const S b1 = S(o_.beta1), b2 = S(o_.beta2), c1 = S(1) - b1, c2 = S(1) - b2, eps = S(o_.eps);
  m = b1 * m + c1 * g;
  v = b2 * v + c2 * g.square();
  if (o_.eps_inside_sqrt)
    p -= step_size_ * m / (v * inv_bc2_ + eps).sqrt();
  else
    p -= step_size_ * m / (v.sqrt() * inv_sqrt_bc2_ + eps);
}

template <class S>
void Adam<S>::step(S* params, const S* grad, double lr) {
  begin_step(lr);
  update(params, grad, 0, m_.size());
}

template class Adam<float>;
template class Adam<double>;

}  // namespace alcal
