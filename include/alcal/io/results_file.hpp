#pragma once
// Tidy result tables: one row per (method, mode, batch, pool, rep, iteration, scenario,
// model kind), with
// numbers written to round-trip (%.17g) so that equal runs give equal bytes. Timings
// go to a separate table: they differ from run to run.
#include <string>
#include <vector>

#include "alcal/calib/calibration.hpp"

namespace alcal {

// What identifies a calibration cell in the tables.
struct CellKey {
  std::string method, mode;
  long batch = 0, pool = 0;       // batch 0: a pose-count schedule (see n_train)
  std::string scenario = "none";  // the scenario file's name (none: --true-robot or nominal)
  std::string model = "mlp";      // model kind
};
// The key of a run of `c` (scenario: the scenario file's stem, or "none").
CellKey results_key(const CalibrationConfig& c, const std::string& scenario);

std::string results_header();
std::string timing_header();
// The rows of `records` (no header).
std::string results_rows(const CellKey& key, const std::vector<IterationRecord>& records);
std::string timing_rows(const CellKey& key, const std::vector<IterationRecord>& records);

}  // namespace alcal
