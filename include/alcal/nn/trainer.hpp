#pragma once
// Mini-batch training with Adam: per-epoch shuffling from the run's RNG, dropout in
// training (optional), learning-rate schedules, a validation set with early stopping
// and a per-epoch callback (the CLI draws its progress bar from it).
#include <functional>
#include <limits>

#include "alcal/core/rng.hpp"
#include "alcal/nn/adam.hpp"
#include "alcal/nn/mlp.hpp"

namespace alcal {

enum class LrSchedule : std::uint8_t { Constant, Step, Cosine };

struct TrainOptions {
  int epochs = 1500;             // thesis Table 4.3
  int batch_size = 10;           // thesis Table 4.3
  double learning_rate = 1e-7;   // thesis Table 4.3
  LossKind loss = LossKind::L1;  // thesis §3.2.2
  bool dropout = true;           // dropout active in training (thesis: yes, p = 0.5)
  LrSchedule schedule = LrSchedule::Constant;
  int step_every = 100;  // Step: multiply lr by step_gamma every step_every epochs
  double step_gamma = 0.5;
  double cosine_floor = 0.0;  // Cosine: final lr as a fraction of learning_rate
  int patience = 0;           // early stopping on the validation loss; 0 = off
  int threads = 1;  // threads of each step's gradient/update blocks (same bits for any count)
};
void validate(const TrainOptions& o);  // throws ConfigError

// The fewest epochs over `samples` in mini-batches of `batch_size` that take at least
// `steps` steps (0 for steps <= 0).
int epochs_for_steps(long steps, long samples, int batch_size);

struct EpochInfo {
  int epoch = 0, epochs = 0;  // 1-based epoch of `epochs`
  double train_loss = 0;      // mean mini-batch loss (with dropout when active)
  double validation_loss = std::numeric_limits<double>::quiet_NaN();
};
using EpochCallback = std::function<void(const EpochInfo&)>;

struct TrainReport {
  int epochs_run = 0;
  double final_train_loss = 0;
  double best_validation_loss = std::numeric_limits<double>::quiet_NaN();
  bool stopped_early = false;
};

// Trains `net` on the columns of X (inputs × n) and Y (outputs × n), both already
// standardized. Draws the shuffles and the dropout key from `rng`. With a validation
// set and patience > 0, stops after `patience` epochs without improvement and
// restores the best parameters.
template <class S>
TrainReport train(Mlp<S>& net, Adam<S>& adam, const typename Mlp<S>::Matrix& X,
                  const typename Mlp<S>::Matrix& Y, const TrainOptions& options, Rng& rng,
                  const EpochCallback& on_epoch = {},
                  const typename Mlp<S>::Matrix* X_validation = nullptr,
                  const typename Mlp<S>::Matrix* Y_validation = nullptr);

// Mean loss of net (no dropout) on X, Y.
template <class S>
double evaluate_loss(const Mlp<S>& net, const typename Mlp<S>::Matrix& X,
                     const typename Mlp<S>::Matrix& Y, LossKind loss);

}  // namespace alcal
