#pragma once
// The calibration routine (thesis §4.5, Figures 4.9–4.11): pretrain the network on
// random samples of the nominal robot, then for each iteration select a batch of k
// configurations (pool or query mode), label them with the true robot, add them to the
// training set, train on the whole training set and evaluate on a fixed test set of
// random configurations of the true robot. Repetitions use seeds s, s+1, ...
//
// Model kinds (docs/model-kinds.md):
//   mlp    — the thesis: the network predicts the pose, pretrained on the nominal robot.
//   hybrid — the network predicts the correction of a kinematic model's pose: the DH
//            parameters identified from the measured poses so far (or the nominal robot);
//            no pretraining (a zero network is the kinematic model).
//   dh     — classical calibration: DH parameters identified from the measured poses.
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "alcal/calib/metrics.hpp"
#include "alcal/calib/preset.hpp"
#include "alcal/calib/stopping.hpp"
#include "alcal/kinematics/dh_chain.hpp"
#include "alcal/kinematics/dh_identification.hpp"
#include "alcal/kinematics/true_robot.hpp"
#include "alcal/select/query_selector.hpp"

namespace alcal {

enum class ModelKind { Mlp, Hybrid, Dh };
ModelKind model_kind_from_string(
    const std::string& name);  // "mlp", "hybrid", "dh"; throws ConfigError
std::string to_string(ModelKind k);

struct CalibrationConfig {
  ModelKind model_kind = ModelKind::Mlp;
  bool hybrid_on_nominal =
      false;  // hybrid: correct the nominal robot instead of the identified one
  IdentificationOptions identification{.include_fixed_links = true};  // hybrid and dh
  Preset preset = preset_by_name(kDefaultPreset);
  Method method = Method::Gsx;
  bool query_mode = false;   // query synthesis (DIRECT) instead of a pool
  Eigen::Index batch = 250;  // k: configurations measured per iteration
  int iterations = 5;
  // Measured poses after each iteration (strictly increasing, e.g. 25, 50, 100, 250):
  // when set, replaces batch and iterations (iteration i measures counts[i] - counts[i-1]).
  std::vector<Eigen::Index> pose_counts;
  Eigen::Index pool_size = 20000;  // pool mode (thesis: 10000 or 20000)
  int repetitions = 1;
  std::uint64_t seed = 1;                      // repetition r uses seed + r
  Eigen::Index test_size = 1000;               // thesis §4.4
  long query_evaluations = kQueryEvaluations;  // DIRECT budget per synthesized pick
  double query_seconds = 0;                    // > 0: a time budget instead (the thesis: 1 s)
  BoxMinimizer minimizer;                      // empty: our DIRECT
  DirectMode direct_mode = DirectMode::Jones;
  bool normalize_inputs = false;        // selector distances on joints scaled to their range
  Eigen::Index diverse_candidates = 0;  // mcd-diverse: m (0: 5·batch)
  double uncertainty_weight = 1.0;      // mcd-diverse: w
  double movement_penalty = 0;  // cost-sensitive selection λ (SelectorOptions::movement_penalty)
  // maxdet and bait: features and criterion settings. Their jacobian features linearize
  // the identified DH model (dh; the base of hybrid) with rows weighted by 1/σ of `noise`
  // (a zero σ: the scenarios' 0.1 mm and 0.05°).
  DesignSettings design;
  bool route_batches =
      false;  // measure each batch along a short route (short_route), not in pick order
  MeasurementNoise noise;  // on the labels of the true robot
  StoppingRules stopping;  // optional early stops (iterations stays the maximum)
  int threads = 1;         // selectors, predictions and training steps (same results for any count)
};
void validate(const CalibrationConfig& c);  // throws ConfigError naming the field
int iteration_count(const CalibrationConfig& c);
Eigen::Index batch_size(const CalibrationConfig& c, int iteration);  // 1-based

// One evaluated state: iteration 0 is the pretrained network.
struct IterationRecord {
  int repetition = 0;
  int iteration = 0;
  Eigen::Index n_train = 0;
  PoseErrors errors;
  double validation_mm =
      std::numeric_limits<double>::quiet_NaN();  // held-out measured poses (validation rules)
  double uncertainty =
      std::numeric_limits<double>::quiet_NaN();  // McD mean pool uncertainty (uncertainty rule)
  std::string stopped_by;  // the stopping rule that ended the repetition here, if any
  // Model kind dh: the linearized identification's prediction of position_mm (and its
  // rms) from the measured configurations alone (predicted_position_error).
  double predicted_mm = std::numeric_limits<double>::quiet_NaN();
  double predicted_rms_mm = std::numeric_limits<double>::quiet_NaN();
  double travel_deg =
      0;  // joint travel Σ|Δq| [deg] measuring this batch, from the previous measured configuration
  double seconds_select = 0, seconds_label = 0, seconds_train = 0, seconds_eval = 0;
};

struct CalibrationProgress {
  int repetition, repetitions, iteration, iterations;
  int epoch, epochs;  // of the training under way (0 when not training)
  const char* stage;  // "pretrain", "select", "label", "train", "eval"
};
using CalibrationCallback = std::function<void(const CalibrationProgress&)>;

// Runs every repetition. `nominal` is the model the network is pretrained on; `truth`
// labels the calibration batches and the test set.
std::vector<IterationRecord> run_calibration(const CalibrationConfig& config,
                                             const DhChain& nominal, const TrueRobot& truth,
                                             const CalibrationCallback& progress = {});

// One batch of `batch` configurations chosen by `method` with the selection settings of
// `c`: from the pool in pool mode (pool set; the picks are marked taken), synthesized in the
// nominal joint box otherwise.
Selection select_batch(const CalibrationConfig& c, const DhChain& nominal,
                       std::optional<Pool>& pool, const SelectionInputs& in, Method method,
                       Eigen::Index batch, Rng& rng);

// Mean and standard error of the mean over repetitions, per iteration.
struct IterationSummary {
  int iteration = 0;
  Eigen::Index n_train = 0;
  int repetitions = 0;
  PoseErrors mean, sem;
  double travel_deg = 0;     // mean joint travel of the iteration's batch
  double seconds_total = 0;  // mean wall time of the iteration (select + label + train + eval)
};
std::vector<IterationSummary> summarize(const std::vector<IterationRecord>& records);

}  // namespace alcal
