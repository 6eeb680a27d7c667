#pragma once
// Named bundles of every learning setting of a calibration run.
//   thesis              — every number printed in the thesis (Tables 4.3, 4.4, §4.2–4.5).
//   thesis-as-reported  — the same protocol with the learning rates and no dropout in
//                         training, which reproduce the error level the thesis reports
//                         (see docs/reproducing-the-thesis.md).
//   default             — ours: chosen to beat the thesis on error and time.
#include <string>
#include <vector>

#include "alcal/nn/adam.hpp"
#include "alcal/nn/mc_dropout.hpp"
#include "alcal/nn/mlp.hpp"
#include "alcal/nn/trainer.hpp"

namespace alcal {

struct Preset {
  std::string name;
  MlpConfig network;  // plain models: 7-256-128-64-7, ReLU, dropout 0.5 (thesis Table 4.3)
  AdamOptions adam;   // thesis §3.2.2
  int standardizer_samples = 1000;  // thesis §4.2.2
  int pretrain_samples = 3000;      // thesis §4.2.3
  TrainOptions pretrain;            // thesis Table 4.4: 200 epochs, batch 25, lr 1e-5
  TrainOptions calibrate;           // thesis Table 4.3: 1500 epochs, batch 10, lr 1e-7
  int mc_passes = kMcPasses;
  bool reset_optimizer_each_iteration = false;  // keep Adam's moments across iterations
  // Calibration trains on the measured set T plus replay_ratio·|T| of the pretraining
  // samples (nominal robot), so a small T refines the pretrained map instead of
  // overwriting it. 0 = T only (the thesis).
  double replay_ratio = 0;
  // Plain networks train for at least this many mini-batch steps after each batch
  // (more epochs when |T| is small); 0: calibrate.epochs as given.
  long calibrate_min_steps = 0;
  // Hybrid models: the correction network (its input size becomes 2·dof, sin/cos
  // features), and its training on the measured set after each batch, for at least
  // residual_steps mini-batch steps (epochs follow from |T|).
  MlpConfig residual_network;
  TrainOptions residual;
  long residual_steps = 3000;
  // Every residual_holdout-th measured pose (>= 2 of them) validates the correction
  // network instead of training it; the epoch of least validation loss is kept. With no
  // correction to learn (a DH table suffices) this stops the network fitting the noise.
  // 0: train on every pose for residual_steps.
  int residual_holdout = 5;
  // Plain networks learn each quaternion on the nominal chain's continuous branch
  // instead of the qw >= 0 one, which jumps where the hand's rotation crosses qw = 0
  // (kinematics/quaternion_lift.hpp). false: the thesis's targets.
  bool continuous_quaternions = false;
};

// Overrides of a preset's sizes, for quick studies and tests (negative = keep).
struct PresetOverrides {
  int pretrain_samples = -1, pretrain_epochs = -1, train_epochs = -1;
  double replay_ratio = -1;
  long train_steps = -1;  // sets calibrate_min_steps and residual_steps
};
void apply(const PresetOverrides& o, Preset& p);
void validate(const Preset& p);  // throws FieldError naming the member, or ConfigError

// The preset of a run that names none: the CLI, grid files, Python and CalibrationConfig.
inline constexpr const char* kDefaultPreset = "default";

// Throws ConfigError naming the valid presets.
Preset preset_by_name(const std::string& name);
std::vector<std::string> preset_names();

}  // namespace alcal
