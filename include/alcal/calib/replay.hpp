#pragma once
// Replay of a recorded measurement log (measure/measurement.hpp): the active-learning
// loop run on measurements made ahead of time, to compare selectors on a real arm before
// the next campaign. The log's configurations are split, by configuration, into a
// held-out test set and a pool; each pick's rows are looked up instead of measured; after
// each batch the arm and the cell are identified from the rows picked so far
// (cell_identification.hpp) — model kind hybrid then trains a correction network over
// that arm on the flange poses the rows give (flange_labels.hpp) — and the model is
// scored on the test configurations' rows through the identified cell. Repetition r
// uses seed + r for its split and its selector's draws, so every method of one seed sees
// the same split (paired comparisons).
#include <Eigen/Core>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "alcal/calib/calibration.hpp"
#include "alcal/core/rng.hpp"
#include "alcal/measure/cell_identification.hpp"
#include "alcal/measure/simulated_cell.hpp"
#include "alcal/measure/target_errors.hpp"

namespace alcal {

struct ReplaySettings {
  double test_fraction = 0.5;  // of the configurations, held out (0 < f < 1)
  CellIdentificationOptions identification;
  void validate() const;  // throws FieldError naming the member
};

// The configuration ids of the test set and of the pool (each in the log's order).
struct ReplaySplit {
  std::vector<int> test, pool;
};
// A seeded split of m's configurations: round(f · n) of them, at least 1, for the test
// set and the rest (at least 1) for the pool. Throws ConfigError when m has fewer than 2.
ReplaySplit split_configurations(const MeasurementSet& m, double test_fraction, Rng& rng);
// The split run_replay makes in repetition `repetition` of seed `seed`.
ReplaySplit replay_split(const MeasurementSet& m, double test_fraction, std::uint64_t seed,
                         int repetition);

struct ReplayRecord {
  int repetition = 0;
  int iteration = 0;             // 1, 2, ...: after each batch
  Eigen::Index poses = 0;        // configurations picked so far
  Eigen::Index rows = 0;         // their rows (a configuration may have lost some)
  Eigen::Index rejected = 0;     // of those, the rows identification dropped as gross errors
  TargetErrorSummary test;       // every target on the test rows
  int rank = 0, parameters = 0;  // of the identification
  // auto: the regime this batch was chosen in and the position lack of fit behind it.
  std::string design_regime;
  double lack_of_fit = std::numeric_limits<double>::quiet_NaN();
  double seconds_select = 0, seconds_fit = 0;  // fit: identification (and training)
};

struct ReplayProgress {
  int repetition, repetitions, iteration, iterations;
};
using ReplayCallback = std::function<void(const ReplayProgress&)>;

// Throws FieldError for the settings a loop on target rows cannot run (model kind mlp,
// igs, a network's method for dh, query mode, stopping rules); run_replay and
// run_simulated_cell check it before any work.
void validate_row_loop(const CalibrationConfig& c);

// Runs c's schedule (batch and iterations, or pose counts; repetitions; seed) with c's
// selection method and settings in pool mode, c's model kind (dh or hybrid; hybrid with
// the nominal base fits the cell only), on the log m of `nominal` measured in `cell`
// (blocks it lacks are unknown). Throws FieldError for what a replay cannot run (model
// kind mlp, igs, a network's method for dh, query mode) and ConfigError for a schedule
// that the pool cannot hold or a batch identification cannot start from.
std::vector<ReplayRecord> run_replay(const CalibrationConfig& c, const ReplaySettings& settings,
                                     const SerialChain& nominal, const MeasurementSet& m,
                                     const SensorCell& cell, const ReplayCallback& progress = {});

// The same loop on a simulated cell instead of a log: the true arm measured live through
// `true_cell` (its first station, every target) with `noise`, the candidates a seeded sample
// of the nominal joint box (c.selection.pool_size), the test rows noise-free at
// c.schedule.test_size random configurations (the error to the real targets).
// Identification starts from every block of the cell unknown; the design's σ is that of
// the sensor's rows. settings.test_fraction is not used.
std::vector<ReplayRecord> run_simulated_cell(const CalibrationConfig& c,
                                             const ReplaySettings& settings,
                                             const SerialChain& nominal, const TrueRobot& truth,
                                             const SensorCell& true_cell, const SensorNoise& noise,
                                             const ReplayCallback& progress = {});

// The mean and standard error of the test rows' mean error over repetitions, per iteration.
struct ReplaySummary {
  int iteration = 0;
  Eigen::Index poses = 0;
  int repetitions = 0;
  double mean_mm = 0, sem_mm = 0;
};
std::vector<ReplaySummary> summarize(const std::vector<ReplayRecord>& records);

// A row-loop iteration as the pose loop's record, for the tables both loops share (an
// experiment grid's): n_train the configurations picked, position_mm the test rows' mean
// target error, geodesic_deg and angular_rad their mean rotation error (NaN for point
// targets), travel NaN (a row loop plans no route); the fit's time counts as training.
IterationRecord iteration_record(const ReplayRecord& r);

}  // namespace alcal
