#pragma once
// The calibration routine (thesis §4.5, Figures 4.9–4.11): pretrain the network on
// random samples of the nominal robot, then for each iteration select a batch of k
// configurations (pool or query mode), label them with the true robot, add them to the
// training set, train on the whole training set and evaluate on a fixed test set of
// random configurations of the true robot. Repetitions use seeds s, s+1, ...
//
// The settings are composed of parts (calib/model_settings.hpp, selection_settings.hpp,
// schedule.hpp, preset.hpp, stopping.hpp), each with its defaults and its validate().
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "alcal/calib/metrics.hpp"
#include "alcal/calib/model_settings.hpp"
#include "alcal/calib/preset.hpp"
#include "alcal/calib/schedule.hpp"
#include "alcal/calib/selection_settings.hpp"
#include "alcal/calib/stopping.hpp"
#include "alcal/kinematics/dh_chain.hpp"
#include "alcal/kinematics/true_robot.hpp"

namespace alcal {

struct CalibrationConfig {
  ModelSettings model;
  Preset preset = preset_by_name(kDefaultPreset);
  SelectionSettings selection;
  ScheduleSettings schedule;
  MeasurementNoise noise;  // on the labels of the true robot
  StoppingRules stopping;  // optional early stops (the schedule stays the maximum)
  int threads = 1;         // selectors, predictions and training steps (same results for any count)
};
// Validates each part and how they combine; throws FieldError naming the member's path
// ("schedule.batch", "selection.design.ridge"), or ConfigError.
void validate(const CalibrationConfig& c);
// Validates only what select_batch reads of c beyond the preset: the selection settings
// (under "selection") and the noise (`alcal select`, Python's select and query).
void validate_selection(const CalibrationConfig& c);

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
  // auto: the regime this batch was chosen in and the lack of fit that chose it (the
  // measured poses' mean squared residual over σ², position and rotation; NaN: none yet).
  std::string design_regime;
  double lack_of_fit_position = std::numeric_limits<double>::quiet_NaN();
  double lack_of_fit_rotation = std::numeric_limits<double>::quiet_NaN();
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
