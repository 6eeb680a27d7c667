#pragma once
// One strategy per model kind: how the calibration loop turns measured poses into a pose
// model, predicts with it, and what it offers the selectors (docs/model-kinds.md).
//   mlp    — pretrained on the nominal robot, then trained on the measured set (+ replay);
//   hybrid — a correction network over a DH model (identified, or the nominal robot);
//   dh     — the DH parameters identified from the measured poses.
// A new model kind is one more subclass and one more case in make_model_strategy.
#include <Eigen/Core>
#include <memory>

#include "alcal/calib/calibration.hpp"
#include "alcal/core/rng.hpp"
#include "alcal/model/model.hpp"
#include "alcal/nn/trainer.hpp"

namespace alcal {

// What the strategies of one repetition share: the settings, the nominal robot, the
// configurations the standardizers are fitted on, and the repetition's random streams.
struct StrategyContext {
  const CalibrationConfig& config;
  const DhChain& nominal;
  const Eigen::MatrixXd& standardizer_samples;
  Rng init;   // network initializations (hybrid: a fork per iteration)
  Rng train;  // shuffling and dropout of every training run, in order
};

class ModelStrategy {
 public:
  virtual ~ModelStrategy() = default;
  // Before any measurement (iteration 0). Pretraining samples Q, Y of the nominal robot.
  virtual void pretrain(const Eigen::MatrixXd& Q, const Eigen::MatrixXd& Y,
                        const EpochCallback& on_epoch);
  // After each batch (iteration >= 1): fit to all measured training poses TQ, TY.
  virtual void fit(const Eigen::MatrixXd& TQ, const Eigen::MatrixXd& TY, int iteration,
                   const EpochCallback& on_epoch) = 0;
  // Predicted poses (7 × N) of configurations Q [rad].
  virtual Eigen::MatrixXd predict(const Eigen::MatrixXd& Q) const = 0;
  // What selectors read: the network (none for dh), and the identified DH model whose
  // Jacobian the design selectors linearize (none when nothing is identified).
  virtual const Model* network() const { return nullptr; }
  virtual const DhChain* identified() const { return nullptr; }
  // Whether the network has an MC-dropout uncertainty yet (a new hybrid network is the
  // zero correction: McD's first batch is random).
  virtual bool has_uncertainty(Eigen::Index measured) const;
  // Model-specific entries of an iteration's record (dh: the linearized prediction).
  virtual void annotate(IterationRecord& record, const Eigen::MatrixXd& TQ,
                        const Eigen::MatrixXd& Qtest) const;
};

std::unique_ptr<ModelStrategy> make_model_strategy(const StrategyContext& context);

// The training of a hybrid model's correction network on a measured set Q, Y, shared by
// the hybrid strategy and `alcal train --hybrid`: `options` as given (epochs set). With
// holdout k > 0 and at least 2k poses, every k-th pose validates instead of training and
// the epoch of least validation loss is kept; with a validation set VQ, VY instead, it
// validates on that (early stopping by options.patience).
TrainReport train_correction(Model& model, Adam<float>& adam, const Eigen::MatrixXd& Q,
                             const Eigen::MatrixXd& Y, TrainOptions options, int holdout, Rng& rng,
                             const EpochCallback& on_epoch = {},
                             const Eigen::MatrixXd* VQ = nullptr,
                             const Eigen::MatrixXd* VY = nullptr);

}  // namespace alcal
