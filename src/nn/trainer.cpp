#include "alcal/nn/trainer.hpp"

#include <cmath>
#include <numeric>
#include <string>

#include "alcal/core/error.hpp"

namespace alcal {

void validate(const TrainOptions& o) {
  if (o.epochs < 0)
    throw ConfigError("TrainOptions::epochs = " + std::to_string(o.epochs) + "; must be >= 0");
  if (o.batch_size < 1)
    throw ConfigError("TrainOptions::batch_size = " + std::to_string(o.batch_size) +
                      "; must be >= 1");
  if (!(o.learning_rate > 0 && std::isfinite(o.learning_rate)))
    throw ConfigError("TrainOptions::learning_rate = " + std::to_string(o.learning_rate) +
                      "; must be > 0");
  if (o.step_every < 1) throw ConfigError("TrainOptions::step_every must be >= 1");
  if (o.patience < 0) throw ConfigError("TrainOptions::patience must be >= 0");
  if (o.threads < 1) throw ConfigError("TrainOptions::threads must be >= 1");
}

namespace {
double epoch_learning_rate(const TrainOptions& o, int epoch /*0-based*/) {
  switch (o.schedule) {
    case LrSchedule::Constant:
      return o.learning_rate;
    case LrSchedule::Step:
      return o.learning_rate * std::pow(o.step_gamma, epoch / o.step_every);
    case LrSchedule::Cosine: {
      const double t = o.epochs > 1 ? double(epoch) / (o.epochs - 1) : 1.0;
      const double floor = o.cosine_floor * o.learning_rate;
      return floor + (o.learning_rate - floor) * 0.5 * (1 + std::cos(3.14159265358979323846 * t));
    }
  }
  return o.learning_rate;
}
}  // namespace

template <class S>
double evaluate_loss(const Mlp<S>& net, const typename Mlp<S>::Matrix& X,
                     const typename Mlp<S>::Matrix& Y, LossKind loss) {
  constexpr Eigen::Index block = 512;
  MlpWorkspace<S> ws(net, block);
  double sum = 0;
  for (Eigen::Index c = 0; c < X.cols(); c += block) {
    const Eigen::Index n = std::min(block, X.cols() - c);
    net.forward(X.col(c).data(), n, nullptr, nullptr, ws);
    sum += double(loss_value<S>(ws.output(n), Y.middleCols(c, n), loss)) * double(n);
  }
  return sum / double(X.cols());
}

template <class S>
TrainReport train(Mlp<S>& net, Adam<S>& adam, const typename Mlp<S>::Matrix& X,
                  const typename Mlp<S>::Matrix& Y, const TrainOptions& o, Rng& rng,
                  const EpochCallback& on_epoch, const typename Mlp<S>::Matrix* Xv,
                  const typename Mlp<S>::Matrix* Yv) {
  validate(o);
  using Matrix = typename Mlp<S>::Matrix;
  const Eigen::Index n = X.cols();
  if (X.rows() != net.input_size() || Y.rows() != net.output_size() || Y.cols() != n)
    throw ConfigError("train: data sizes " + std::to_string(X.rows()) + "x" + std::to_string(n) +
                      " / " + std::to_string(Y.rows()) + "x" + std::to_string(Y.cols()) +
                      " do not match the network " + std::to_string(net.input_size()) + " -> " +
                      std::to_string(net.output_size()));
  if (n == 0) throw ConfigError("train: empty training set");
  const bool validating = Xv && Yv && Xv->cols() > 0;
  const Eigen::Index B = std::min<Eigen::Index>(o.batch_size, n);
  MlpWorkspace<S> ws(net, B);
  Matrix Xb(X.rows(), B), Yb(Y.rows(), B);
  // An Eigen vector, not std::vector: 64-byte aligned like the parameters, so Adam's
  // vectorized pass peels the same scalar prefix every run (bitwise reproducibility).
  typename Mlp<S>::Vector grad(net.num_params());
  std::vector<std::uint64_t> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  const std::uint64_t dropout_key = rng.key();
  TrainReport report;
  typename Mlp<S>::Vector best_params;
  int since_best = 0;
  for (int epoch = 0; epoch < o.epochs; ++epoch) {
    for (Eigen::Index i = n - 1; i > 0; --i)  // Fisher–Yates
      std::swap(order[std::size_t(i)], order[rng.below(std::uint64_t(i + 1))]);
    const double lr = epoch_learning_rate(o, epoch);
    double loss_sum = 0;
    for (Eigen::Index start = 0; start < n; start += B) {
      const Eigen::Index m = std::min(B, n - start);
      for (Eigen::Index j = 0; j < m; ++j) {
        Xb.col(j) = X.col(Eigen::Index(order[std::size_t(start + j)]));
        Yb.col(j) = Y.col(Eigen::Index(order[std::size_t(start + j)]));
      }
      const DropoutKey key{dropout_key, std::uint64_t(adam.steps())};
      loss_sum +=
          double(net.train_step(Xb.data(), Yb.data(), m, o.loss, o.dropout ? &key : nullptr,
                                order.data() + start, adam, lr, grad.data(), ws, o.threads)) *
          double(m);
    }
    EpochInfo info{epoch + 1, o.epochs, loss_sum / double(n)};
    if (validating) {
      info.validation_loss = evaluate_loss(net, *Xv, *Yv, o.loss);
      if (!(info.validation_loss >=
            report.best_validation_loss)) {  // also true for the first (NaN)
        report.best_validation_loss = info.validation_loss;
        if (o.patience > 0) best_params = net.params();
        since_best = 0;
      } else {
        ++since_best;
      }
    }
    report.epochs_run = epoch + 1;
    report.final_train_loss = info.train_loss;
    if (on_epoch) on_epoch(info);
    if (validating && o.patience > 0 && since_best >= o.patience) {
      report.stopped_early = true;
      break;
    }
  }
  if (validating && o.patience > 0 && best_params.size() == net.num_params())
    net.params() = best_params;
  return report;
}

int epochs_for_steps(long steps, long samples, int batch_size) {
  if (steps <= 0) return 0;
  const long per_epoch = std::max(1L, (samples + batch_size - 1) / batch_size);
  return int((steps + per_epoch - 1) / per_epoch);
}

template TrainReport train<float>(Mlp<float>&, Adam<float>&, const Mlp<float>::Matrix&,
                                  const Mlp<float>::Matrix&, const TrainOptions&, Rng&,
                                  const EpochCallback&, const Mlp<float>::Matrix*,
                                  const Mlp<float>::Matrix*);
template TrainReport train<double>(Mlp<double>&, Adam<double>&, const Mlp<double>::Matrix&,
                                   const Mlp<double>::Matrix&, const TrainOptions&, Rng&,
                                   const EpochCallback&, const Mlp<double>::Matrix*,
                                   const Mlp<double>::Matrix*);
template double evaluate_loss<float>(const Mlp<float>&, const Mlp<float>::Matrix&,
                                     const Mlp<float>::Matrix&, LossKind);
template double evaluate_loss<double>(const Mlp<double>&, const Mlp<double>::Matrix&,
                                      const Mlp<double>::Matrix&, LossKind);

}  // namespace alcal
