#pragma once
// Named bundles of every learning setting of a calibration run.
//   thesis              — every number printed in the thesis (Tables 4.3, 4.4, §4.2–4.5).
//   thesis-as-reported  — the same protocol with the learning rates and no dropout in
//                         training, which reproduce the error level the thesis reports
//                         (see README, "The thesis presets").
//   default             — ours: chosen to beat the thesis on error and time.
#include <string>
#include <vector>

#include "alcal/nn/adam.hpp"
#include "alcal/nn/mlp.hpp"
#include "alcal/nn/trainer.hpp"

namespace alcal {

struct Preset {
  std::string name;
  MlpConfig network;             // 7-256-128-64-7, ReLU, dropout 0.5 (thesis Table 4.3)
  AdamOptions adam;              // thesis §3.2.2
  int standardizer_samples = 1000;  // thesis §4.2.2
  int pretrain_samples = 3000;      // thesis §4.2.3
  TrainOptions pretrain;            // thesis Table 4.4: 200 epochs, batch 25, lr 1e-5
  TrainOptions calibrate;           // thesis Table 4.3: 1500 epochs, batch 10, lr 1e-7
  int mc_passes = 25;               // thesis §4.3
  bool reset_optimizer_each_iteration = false;  // keep Adam's moments across iterations
};

// Throws ConfigError naming the valid presets.
Preset preset_by_name(const std::string& name);
std::vector<std::string> preset_names();

}  // namespace alcal
