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
  return p;
}
}  // namespace

std::vector<std::string> preset_names() { return {"thesis", "thesis-as-reported", "default"}; }

Preset preset_by_name(const std::string& name) {
  Preset p = thesis();
  if (name == "thesis") return p;
  if (name == "thesis-as-reported") {
    // ../shared/notes/thesis-protocol.md: lr 1e-3 / 1e-5 and dropout off in training
    // give the thesis's reported level (about 11 mm -> 8.7 mm).
    p.name = name;
    p.pretrain.learning_rate = 1e-3;
    p.calibrate.learning_rate = 1e-5;
    p.pretrain.dropout = p.calibrate.dropout = false;
    return p;
  }
  if (name == "default") {
    p.name = name;
    // A light dropout keeps MC-dropout uncertainty meaningful without costing accuracy;
    // cosine-annealed Adam from 1e-3 converges in far fewer epochs than the thesis's 1500.
    p.network.dropout = 0.05;
    p.pretrain.dropout = p.calibrate.dropout = false;
    p.pretrain.epochs = 150;
    p.pretrain.batch_size = 32;
    p.pretrain.learning_rate = 2e-3;
    p.pretrain.schedule = LrSchedule::Cosine;
    p.pretrain.cosine_floor = 0.01;
    p.calibrate.epochs = 60;
    p.calibrate.batch_size = 32;
    p.calibrate.learning_rate = 5e-4;
    p.calibrate.schedule = LrSchedule::Cosine;
    p.calibrate.cosine_floor = 0.01;
    p.reset_optimizer_each_iteration = true;
    return p;
  }
  std::string valid;
  for (const auto& n : preset_names()) valid += (valid.empty() ? "" : ", ") + n;
  throw ConfigError("unknown preset '" + name + "' (valid: " + valid + ")");
}

}  // namespace alcal
