#include "alcal/io/settings_table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "alcal/select/method_registry.hpp"
#include "alcal/select/selector.hpp"

namespace alcal {

CalibrationConfig calibration_config(const RunSettings& s) {
  CalibrationConfig c = s.config;
  c.preset = preset_by_name(s.preset);
  apply(s.overrides, c.preset);
  return c;
}

namespace {

// A row's accessor from a getter and a setter written as captureless lambdas.
template <class T, class Get, class Set>
SettingAccessor access(Get get, Set set) {
  return SettingAccess<T>{+get, +set};
}

using Check = SettingCheck;

std::vector<SettingRow> make_table() {
  using S = RunSettings;
  const Check none = Check::none(), nonneg = Check::at_least(0);
  static const std::string method_help = method_names(" | ");
  return {
      {"--preset", "preset", "", "thesis | thesis-as-reported | default",
       access<std::string>([](const S& s) { return s.preset; },
                           [](S& s, const std::string& v) {
                             preset_by_name(v);  // an unknown name fails here, naming the valid
                             s.preset = v;
                           }),
       none, none},
      {"--method", "", "selection.method", method_help.c_str(),
       access<std::string>(
           [](const S& s) { return to_string(s.config.selection.method); },
           [](S& s, const std::string& v) { s.config.selection.method = method_from_string(v); }),
       none, none},
      {"--features", "features", "selection.design.features",
       "maxdet, bait, lcmd: feature map, auto | jacobian (the identified DH model's pose "
       "Jacobian; dh, hybrid; auto there) | grad (the network's sketched parameter "
       "gradients; mlp, hybrid; auto for mlp) | last (its last hidden layer) | combined "
       "(jacobian and grad; hybrid)",
       access<std::string>([](const S& s) { return to_string(s.config.selection.design.features); },
                           [](S& s, const std::string& v) {
                             s.config.selection.design.features = feature_map_from_string(v);
                           }),
       none, none},
      {"--sketch-dim", "sketch_dim", "selection.design.sketch_dim",
       "grad, combined: sketch dimension p",
       access<long>([](const S& s) { return long(s.config.selection.design.sketch_dim); },
                    [](S& s, const long& v) { s.config.selection.design.sketch_dim = v; }),
       none, Check::at_least(1)},
      {"--exchange", "exchange", "selection.design.exchange",
       "maxdet, bait: improve each greedy batch by exchanges (Fedorov) until none helps",
       access<bool>([](const S& s) { return s.config.selection.design.exchange; },
                    [](S& s, const bool& v) { s.config.selection.design.exchange = v; }),
       none, none, false},
      {"--ridge", "ridge", "selection.design.ridge",
       "maxdet, bait: prior precision, relative to one candidate's information",
       access<double>([](const S& s) { return s.config.selection.design.ridge; },
                      [](S& s, const double& v) { s.config.selection.design.ridge = v; }),
       none, Check::positive()},
      {"--bait-targets", "bait_targets", "selection.design.bait_targets",
       "bait: pool points whose mean predicted variance it reduces (0: all)",
       access<long>([](const S& s) { return long(s.config.selection.design.bait_targets); },
                    [](S& s, const long& v) { s.config.selection.design.bait_targets = v; }),
       none, nonneg},
      {"--mode", "", "selection.mode", "pool | query",
       access<std::string>([](const S& s) { return to_string(s.config.selection.mode); },
                           [](S& s, const std::string& v) {
                             s.config.selection.mode = selection_mode_from_string(v);
                           }),
       none, none},
      {"--batch", "", "schedule.batch", "configurations measured per iteration (k)",
       access<long>([](const S& s) { return long(s.config.schedule.batch); },
                    [](S& s, const long& v) { s.config.schedule.batch = v; }),
       none, none},
      {"--iterations", "", "schedule.iterations", "iterations",
       access<int>([](const S& s) { return s.config.schedule.iterations; },
                   [](S& s, const int& v) { s.config.schedule.iterations = v; }),
       none, none},
      {"--pool-size", "", "selection.pool_size", "pool size (pool mode)",
       access<long>([](const S& s) { return long(s.config.selection.pool_size); },
                    [](S& s, const long& v) { s.config.selection.pool_size = v; }),
       none, none},
      {"--reps", "repetitions", "schedule.repetitions", "repetitions (seeds s, s+1, ...)",
       access<int>([](const S& s) { return s.config.schedule.repetitions; },
                   [](S& s, const int& v) { s.config.schedule.repetitions = v; }),
       none, Check::at_least(1)},
      {"--seed", "seed", "schedule.seed", "random seed",
       access<std::uint64_t>([](const S& s) { return s.config.schedule.seed; },
                             [](S& s, const std::uint64_t& v) { s.config.schedule.seed = v; }),
       none, nonneg},
      {"--noise-pos", "noise_pos", "", "measurement noise on position [mm]",
       access<double>([](const S& s) { return s.config.noise.position_mm; },
                      [](S& s, const double& v) { s.config.noise.position_mm = v; }),
       nonneg, nonneg, false},
      {"--noise-rot", "noise_rot", "", "measurement noise on orientation [deg]",
       access<double>([](const S& s) { return s.config.noise.rotation_deg; },
                      [](S& s, const double& v) { s.config.noise.rotation_deg = v; }),
       nonneg, nonneg, false},
      {"--model-kind", "", "model.kind",
       "mlp (the thesis) | hybrid (network corrects a DH model) | dh (DH identification)",
       access<std::string>(
           [](const S& s) { return to_string(s.config.model.kind); },
           [](S& s, const std::string& v) { s.config.model.kind = model_kind_from_string(v); }),
       none, none},
      {"--hybrid-base", "hybrid_base", "model.base",
       "hybrid: the DH model corrected: identified | nominal",
       access<std::string>(
           [](const S& s) { return to_string(s.config.model.base); },
           [](S& s, const std::string& v) { s.config.model.base = hybrid_base_from_string(v); }),
       none, none},
      {"--compliance", "compliance", "model.identification.joint_errors.compliance",
       "dh and hybrid: joint compliance identified with the geometry: none | lumped (the "
       "products of compliances and mass moments) | joints (one compliance a joint, the "
       "masses from the robot file)",
       access<std::string>(
           [](const S& s) {
             return to_string(s.config.model.identification.joint_errors.compliance);
           },
           [](S& s, const std::string& v) {
             s.config.model.identification.joint_errors.compliance = compliance_form_from_string(v);
           }),
       none, none},
      {"--payload-kg", "payload_kg", "model.identification.joint_errors.payload_kg",
       "compliance joints: a known payload at the tip [kg]",
       access<double>(
           [](const S& s) { return s.config.model.identification.joint_errors.payload_kg; },
           [](S& s, const double& v) {
             s.config.model.identification.joint_errors.payload_kg = v;
           }),
       nonneg, nonneg},
      {"--payload-com", "payload_com_mm", "model.identification.joint_errors.payload_com_mm",
       "compliance joints: the payload's centre of mass in the tip frame, x,y,z [mm]",
       access<std::string>(
           [](const S& s) {
             const Eigen::Vector3d& c = s.config.model.identification.joint_errors.payload_com_mm;
             char text[96];
             std::snprintf(text, sizeof text, "%.17g,%.17g,%.17g", c[0], c[1], c[2]);
             return std::string(text);
           },
           [](S& s, const std::string& v) {
             Eigen::Vector3d c;
             char tail = 0;
             if (std::sscanf(v.c_str(), "%lf,%lf,%lf%c", &c[0], &c[1], &c[2], &tail) != 3 ||
                 !c.allFinite())
               throw FieldError("model.identification.joint_errors.payload_com_mm",
                                " = '" + v + "'; expected three numbers x,y,z [mm]");
             s.config.model.identification.joint_errors.payload_com_mm = c;
           }),
       none, none},
      {"--harmonics", "harmonics", "model.identification.joint_errors.harmonics",
       "dh and hybrid: harmonics 1..K of each joint angle identified as transmission errors",
       access<int>(
           [](const S& s) { return s.config.model.identification.joint_errors.harmonics; },
           [](S& s, const int& v) { s.config.model.identification.joint_errors.harmonics = v; }),
       Check::range(0, 16), Check::range(0, 16)},
      {"--gear-harmonics", "gear_harmonics", "model.identification.joint_errors.gear_harmonics",
       "dh and hybrid: harmonics 1..K of each motor's angle (gear ratio x joint angle) "
       "identified as transmission errors; needs --gear-ratios",
       access<int>(
           [](const S& s) { return s.config.model.identification.joint_errors.gear_harmonics; },
           [](S& s, const int& v) {
             s.config.model.identification.joint_errors.gear_harmonics = v;
           }),
       Check::range(0, 16), Check::range(0, 16)},
      {"--gear-ratios", "gear_ratios", "model.identification.joint_errors.gear_ratios",
       "gear harmonics: each joint's gear ratio N1,N2,... (0 where it is not known)",
       access<std::string>(
           [](const S& s) {
             std::string text;
             for (double n : s.config.model.identification.joint_errors.gear_ratios) {
               char number[32];
               std::snprintf(number, sizeof number, "%.17g", n);
               text += (text.empty() ? "" : ",") + std::string(number);
             }
             return text;
           },
           [](S& s, const std::string& v) {
             std::vector<double> ratios;
             std::size_t at = 0;
             while (!v.empty() && at <= v.size()) {
               const std::size_t comma = std::min(v.find(',', at), v.size());
               const std::string item = v.substr(at, comma - at);
               char* end = nullptr;
               const double n = std::strtod(item.c_str(), &end);
               if (item.empty() || *end != 0 || !(n >= 0 && std::isfinite(n)))
                 throw FieldError("model.identification.joint_errors.gear_ratios",
                                  " = '" + v + "'; expected numbers >= 0, N1,N2,...");
               ratios.push_back(n);
               at = comma + 1;
             }
             s.config.model.identification.joint_errors.gear_ratios = ratios;
           }),
       none, none},
      {"--pose-counts", "pose_counts", "schedule.pose_counts",
       "measured poses after each iteration, e.g. 25,50,100,250 (replaces --batch/--iterations)",
       access<std::vector<long>>(
           [](const S& s) {
             return std::vector<long>(s.config.schedule.pose_counts.begin(),
                                      s.config.schedule.pose_counts.end());
           },
           [](S& s, const std::vector<long>& v) {
             s.config.schedule.pose_counts.assign(v.begin(), v.end());
           }),
       none, none, false},
      {"--evals", "query_evaluations", "selection.query.evaluations",
       "query mode: DIRECT evaluations per pick",
       access<long>([](const S& s) { return s.config.selection.query.evaluations; },
                    [](S& s, const long& v) { s.config.selection.query.evaluations = v; }),
       none, Check::at_least(1)},
      {"--seconds", "query_seconds", "selection.query.seconds",
       "query mode: DIRECT seconds per pick instead (not reproducible)",
       access<double>([](const S& s) { return s.config.selection.query.seconds; },
                      [](S& s, const double& v) { s.config.selection.query.seconds = v; }),
       Check::positive(), none, false},
      {"--optimizer", "optimizer", "",
       "direct | direct-l | nlopt-orig-direct | nlopt-orig-direct-l",
       access<std::string>([](const S& s) { return s.optimizer; },
                           [](S& s, const std::string& v) { s.optimizer = v; }),
       none, none},
      {"--normalize", "normalize", "", "selector distances on joints normalized by their range",
       access<bool>([](const S& s) { return s.config.selection.normalize_inputs; },
                    [](S& s, const bool& v) { s.config.selection.normalize_inputs = v; }),
       none, none, false},
      {"--route", "route", "",
       "measure each batch along a short route (less joint travel) instead of pick order",
       access<bool>([](const S& s) { return s.config.selection.route_batches; },
                    [](S& s, const bool& v) { s.config.selection.route_batches = v; }),
       none, none, false},
      {"--diverse-m", "diverse_m", "selection.diverse_candidates",
       "mcd-diverse: candidates (the m most uncertain; default 5 x batch)",
       access<long>([](const S& s) { return long(s.config.selection.diverse_candidates); },
                    [](S& s, const long& v) { s.config.selection.diverse_candidates = v; }),
       nonneg, nonneg, false},
      {"--uncertainty-weight", "uncertainty_weight", "selection.uncertainty_weight",
       "mcd-diverse: exponent w in min-distance * u^w",
       access<double>([](const S& s) { return s.config.selection.uncertainty_weight; },
                      [](S& s, const double& v) { s.config.selection.uncertainty_weight = v; }),
       nonneg, nonneg},
      {"--movement-penalty", "movement_penalty", "selection.movement_penalty",
       "cost-sensitive selection: utility - lambda * ||dq|| [per rad]",
       access<double>([](const S& s) { return s.config.selection.movement_penalty; },
                      [](S& s, const double& v) { s.config.selection.movement_penalty = v; }),
       nonneg, nonneg, false},
      {"--max-poses", "max_poses", "stopping.max_poses", "stop once this many poses are measured",
       access<long>([](const S& s) { return s.config.stopping.max_poses; },
                    [](S& s, const long& v) { s.config.stopping.max_poses = v; }),
       nonneg, nonneg, false},
      {"--target-mm", "target_mm", "stopping.target_mm",
       "stop when the error on held-out measured poses is <= this [mm]",
       access<double>([](const S& s) { return s.config.stopping.target_mm; },
                      [](S& s, const double& v) { s.config.stopping.target_mm = v; }),
       nonneg, nonneg, false},
      {"--plateau", "plateau_percent", "stopping.plateau_percent",
       "stop when the held-out error improved by less than this [%] ...",
       access<double>([](const S& s) { return s.config.stopping.plateau_percent; },
                      [](S& s, const double& v) { s.config.stopping.plateau_percent = v; }),
       nonneg, nonneg, false},
      {"--plateau-batches", "plateau_batches", "stopping.plateau_batches",
       "... over the last this many batches",
       access<int>([](const S& s) { return s.config.stopping.plateau_batches; },
                   [](S& s, const int& v) { s.config.stopping.plateau_batches = v; }),
       nonneg, nonneg, false},
      {"--uncertainty-below", "uncertainty_below", "stopping.uncertainty_below",
       "stop when McD's mean pool uncertainty is below this",
       access<double>([](const S& s) { return s.config.stopping.uncertainty_below; },
                      [](S& s, const double& v) { s.config.stopping.uncertainty_below = v; }),
       nonneg, nonneg, false},
      {"--pretrain-samples", "pretrain_samples", "", "override the preset's pretraining set size",
       access<int>([](const S& s) { return s.overrides.pretrain_samples; },
                   [](S& s, const int& v) { s.overrides.pretrain_samples = v; }),
       Check::range(1, 100000000), Check::at_least(1), false},
      {"--pretrain-epochs", "pretrain_epochs", "", "override the preset's pretraining epochs",
       access<int>([](const S& s) { return s.overrides.pretrain_epochs; },
                   [](S& s, const int& v) { s.overrides.pretrain_epochs = v; }),
       Check::range(0, 1000000), nonneg, false},
      {"--train-epochs", "train_epochs", "", "override the preset's epochs after each batch",
       access<int>([](const S& s) { return s.overrides.train_epochs; },
                   [](S& s, const int& v) { s.overrides.train_epochs = v; }),
       Check::range(0, 1000000), nonneg, false},
      {"--replay-ratio", "replay_ratio", "",
       "override the preset's replay of pretraining samples (x |T|; 0 for a robot that is not "
       "the nominal one)",
       access<double>([](const S& s) { return s.overrides.replay_ratio; },
                      [](S& s, const double& v) { s.overrides.replay_ratio = v; }),
       nonneg, nonneg, false},
      {"--train-steps", "train_steps", "",
       "at least this many mini-batch steps after each batch (mlp, hybrid)",
       access<long>([](const S& s) { return s.overrides.train_steps; },
                    [](S& s, const long& v) { s.overrides.train_steps = v; }),
       Check::range(1, 100000000), Check::at_least(1), false},
      {"--threads", "threads", "threads",
       "threads for selectors and predictions (results do not depend on it)",
       access<int>([](const S& s) { return s.config.threads; },
                   [](S& s, const int& v) { s.config.threads = v; }),
       Check::range(1, 256), Check::at_least(1), false},
      {"", "test_size", "schedule.test_size", "random test configurations of the true robot",
       access<long>([](const S& s) { return long(s.config.schedule.test_size); },
                    [](S& s, const long& v) { s.config.schedule.test_size = v; }),
       none, Check::at_least(1)},
  };
}

template <class Pick>
const SettingRow* find_row(const std::string& name, Pick pick) {
  if (name.empty()) return nullptr;
  for (const auto& row : settings_table())
    if (name == pick(row)) return &row;
  return nullptr;
}

}  // namespace

const std::vector<SettingRow>& settings_table() {
  static const std::vector<SettingRow> table = make_table();
  return table;
}

const SettingRow* setting_by_flag(const std::string& flag) {
  return find_row(flag, [](const SettingRow& r) { return r.flag; });
}
const SettingRow* setting_by_key(const std::string& key) {
  return find_row(key, [](const SettingRow& r) { return r.key; });
}
const SettingRow* setting_by_field(const std::string& field) {
  return find_row(field, [](const SettingRow& r) { return r.field; });
}

std::string check_failure(const SettingCheck& c, double v) {
  switch (c.kind) {
    case SettingCheck::Kind::None:
      return "";
    case SettingCheck::Kind::AtLeast:
      return v >= double(c.lo) ? "" : "must be >= " + std::to_string(c.lo);
    case SettingCheck::Kind::Positive:
      return v > 0 ? "" : "must be > 0";
    case SettingCheck::Kind::Range:
      return v >= double(c.lo) && v <= double(c.hi)
                 ? ""
                 : "must be in [" + std::to_string(c.lo) + ", " + std::to_string(c.hi) + "]";
  }
  return "";
}

}  // namespace alcal
