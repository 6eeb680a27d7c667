#include "alcal/calib/preset.hpp"

#include "alcal/core/error.hpp"

namespace alcal {

namespace {
Preset thesis() {
  Preset p;
  p.name = "thesis";
  p.pretrain.epochs = 200;
  p.pretrain.batch_size = 25;
  p.pretrain.learning_rate = 1e-5;
  p.calibrate.epochs = 1500;
  p.calibrate.batch_size = 10;
  p.calibrate.learning_rate = 1e-7;
  // Not in the thesis (it has no hybrid model): ours, shared by every preset.
  p.residual_network = p.network;
  p.residual.batch_size = 32;
  p.residual.learning_rate = 1e-3;
  p.residual.dropout = false;
  p.residual.schedule = LrSchedule::Cosine;
  p.residual.cosine_floor = 0.01;
  return p;
}
}  // namespace

void apply(const PresetOverrides& o, Preset& p) {
  if (o.pretrain_samples >= 0) p.pretrain_samples = o.pretrain_samples;
  if (o.pretrain_epochs >= 0) p.pretrain.epochs = o.pretrain_epochs;
  if (o.train_epochs >= 0) p.calibrate.epochs = o.train_epochs;
  if (o.replay_ratio >= 0) p.replay_ratio = o.replay_ratio;
  if (o.train_steps >= 0) p.calibrate_min_steps = p.residual_steps = o.train_steps;
}

void validate(const Preset& p) {
  auto fail = [](const std::string& field, const std::string& value, const std::string& why) {
    throw FieldError(field, " = " + value + "; " + why);
  };
  if (p.calibrate_min_steps < 0)
    fail("calibrate_min_steps", std::to_string(p.calibrate_min_steps), "must be >= 0");
  if (!(p.replay_ratio >= 0)) fail("replay_ratio", std::to_string(p.replay_ratio), "must be >= 0");
  if (p.residual_holdout < 0 || p.residual_holdout == 1)
    fail("residual_holdout", std::to_string(p.residual_holdout), "must be 0 (off) or >= 2");
  if (p.residual_steps < 1)
    fail("residual_steps", std::to_string(p.residual_steps), "must be >= 1");
  if (p.pretrain_samples < 1)
    fail("pretrain_samples", std::to_string(p.pretrain_samples), "must be >= 1");
  if (p.standardizer_samples < 2)
    fail("standardizer_samples", std::to_string(p.standardizer_samples), "must be >= 2");
  validate(p.network);
  validate(p.residual_network);
  validate(p.pretrain);
  validate(p.calibrate);
  validate(p.residual);
}

std::vector<std::string> preset_names() { return {"thesis", "thesis-as-reported", "default"}; }

Preset preset_by_name(const std::string& name) {
  Preset p = thesis();
  if (name == "thesis") return p;
  if (name == "thesis-as-reported") {
    // The printed protocol with lr 1e-3 / 1e-5 and dropout off in training reaches the
    // error level the thesis reports (docs/reproducing-the-thesis.md).
    p.name = name;
    p.pretrain.learning_rate = 1e-3;
    p.calibrate.learning_rate = 1e-5;
    p.pretrain.dropout = p.calibrate.dropout = false;
    return p;
  }
  if (name == "default") {
    // Ours (docs/model-kinds.md, "Presets"): simulation is free, so pretrain on many
    // nominal samples with a fast cosine-annealed Adam; calibrate by short fine-tuning
    // on the measured set plus a replay of pretraining samples, so that a few hundred
    // measurements refine the map instead of overwriting it. A light dropout (0.05,
    // off in training) keeps MC-dropout uncertainty available to McD.
    p.name = name;
    // tanh and the continuous quaternion branch: a smooth network for a smooth map
    // (docs/model-kinds.md, "Presets": 4.7 → 2.3 mm, 2.0° → 0.74° after pretraining).
    p.network.activation = Activation::Tanh;
    p.continuous_quaternions = true;
    p.network.dropout = p.residual_network.dropout = 0.05;
    p.pretrain_samples = 20000;
    p.pretrain.dropout = p.calibrate.dropout = false;
    p.pretrain.epochs =
        75;  // tanh costs more than ReLU: the run stays within the ReLU preset's time
    p.pretrain.batch_size = 64;
    p.pretrain.learning_rate = 3e-3;
    p.pretrain.schedule = LrSchedule::Cosine;
    p.pretrain.cosine_floor = 0.01;
    p.calibrate.epochs = 30;
    p.calibrate.batch_size = 32;
    p.calibrate.learning_rate = 3e-4;
    p.calibrate.schedule = LrSchedule::Cosine;
    p.calibrate.cosine_floor = 0.01;
    p.reset_optimizer_each_iteration = true;
    p.replay_ratio = 16;
    return p;
  }
  std::string valid;
  for (const auto& n : preset_names()) valid += (valid.empty() ? "" : ", ") + n;
  throw ConfigError("unknown preset '" + name + "' (valid: " + valid + ")");
}

}  // namespace alcal
