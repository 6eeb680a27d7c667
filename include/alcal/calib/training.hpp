#pragma once
// Training a pose model on a measured set outside the calibration loop: what `alcal train`
// and Python's alcal.train both do, through this one function.
//   a new network      — the preset's network and pretraining settings, standardizers
//                        fitted on the measured set;
//   from a model       — a copy of it trained further (the preset's calibration settings);
//   a new hybrid model — a correction network over a base robot (the preset's residual
//                        network and settings, epochs from residual_steps), trained as the
//                        calibration loop's hybrid model kind trains it (train_correction).
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>

#include "alcal/calib/preset.hpp"
#include "alcal/model/model.hpp"
#include "alcal/nn/trainer.hpp"

namespace alcal {

struct ModelTrainingOptions {
  std::string preset = kDefaultPreset;
  std::uint64_t seed = 1;               // initialization, shuffling and dropout stream
  std::optional<int> epochs;            // override the preset's epochs
  std::optional<int> batch_size;        // override the preset's mini-batch size
  std::optional<double> learning_rate;  // override the preset's learning rate
  int patience = 0;                     // early stopping on the validation set; 0: off
  int threads = 1;                      // the result does not depend on it
};

struct TrainedModel {
  Model model;
  TrainReport report;
};

// Trains on the configurations Q [rad] (dof × N) and their measured poses Y (7 × N).
// `start`: continue from a copy of this model; `hybrid_base`: a new hybrid model over this
// robot (at most one of the two); neither: a new network. VQ, VY: a validation set (both or
// neither). Throws ConfigError naming the option at fault (ModelTrainingOptions members,
// the TrainOptions they make, validate()) or the joint count that differs.
TrainedModel train_model(const Eigen::MatrixXd& Q, const Eigen::MatrixXd& Y,
                         const ModelTrainingOptions& options, const Model* start = nullptr,
                         const DhChain* hybrid_base = nullptr, const Eigen::MatrixXd* VQ = nullptr,
                         const Eigen::MatrixXd* VY = nullptr, const EpochCallback& on_epoch = {});

}  // namespace alcal
