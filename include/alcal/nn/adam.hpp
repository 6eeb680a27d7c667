#pragma once
// Adam (Kingma & Ba 2015; thesis §3.2.2, Eq. 3.27–3.31) over a contiguous parameter
// vector, one vectorized pass per step. Bias-corrected moments as in PyTorch:
//   m = β1 m + (1-β1) g,  v = β2 v + (1-β2) g²,
//   θ -= α/(1-β1^t) · m / (sqrt(v/(1-β2^t)) + ε).
// The thesis prints ε inside the square root (Eq. 3.31); its code used LibTorch, whose
// form is the one above: `eps_inside_sqrt` selects the printed form.
#include <Eigen/Core>

namespace alcal {

struct AdamOptions {
  double learning_rate = 1e-3;  // α, thesis §3.2.2
  double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
  bool eps_inside_sqrt = false;
};
void validate(const AdamOptions& o);  // throws ConfigError

template <class S>
class Adam {
 public:
  using Vector = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  Adam(Eigen::Index num_params, AdamOptions options = {});
  // One step on params (size n) with gradient grad; lr overrides options.learning_rate
  // when > 0 (learning-rate schedules).
  void step(S* params, const S* grad, double lr = -1);
  // The same step in pieces, so that each block of parameters can be updated while its
  // gradient is still in cache (Mlp::train_step): begin_step once, then update every
  // parameter range [begin, end) exactly once, from any thread.
  void begin_step(double lr = -1);
  void update(S* params, const S* grad, Eigen::Index begin, Eigen::Index end);
  void reset();  // zero moments and step count
  long steps() const { return t_; }
  const AdamOptions& options() const { return o_; }

 private:
  AdamOptions o_;
  Vector m_, v_;
  long t_ = 0;
  S step_size_ = 0, inv_sqrt_bc2_ = 0, inv_bc2_ = 0;
};

extern template class Adam<float>;
extern template class Adam<double>;

}  // namespace alcal
