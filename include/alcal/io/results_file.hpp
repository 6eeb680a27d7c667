#pragma once
// Tidy result tables: one row per (method, mode, batch, pool, rep, iteration), with
// numbers written to round-trip (%.17g) so that equal runs give equal bytes. Timings
// go to a separate table: they differ from run to run.
#include <string>
#include <vector>

#include "alcal/calib/calibration.hpp"

namespace alcal {

// What identifies a calibration cell in the tables.
struct CellKey {
  std::string method, mode;
  long batch = 0, pool = 0;
};

std::string results_header();
std::string timing_header();
// The rows of `records` (no header).
std::string results_rows(const CellKey& key, const std::vector<IterationRecord>& records);
std::string timing_rows(const CellKey& key, const std::vector<IterationRecord>& records);

}  // namespace alcal
