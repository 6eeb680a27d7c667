#include "alcal/io/results_file.hpp"

#include <cstdio>

#include "alcal/io/exact_number.hpp"

namespace alcal {

namespace {
std::string prefix(const CellKey& k, const IterationRecord& r) {
  return k.method + "," + k.mode + "," + std::to_string(k.batch) + "," + std::to_string(k.pool) +
         "," + std::to_string(r.repetition) + "," + std::to_string(r.iteration) + ",";
}
std::string suffix(const CellKey& k) { return "," + k.scenario + "," + k.model + "\n"; }
}  // namespace

CellKey results_key(const CalibrationConfig& c, const std::string& scenario) {
  const bool pool = c.selection.mode == SelectionMode::Pool;
  return {to_string(c.selection.method),
          to_string(c.selection.mode),
          c.schedule.pose_counts.empty() ? long(c.schedule.batch) : 0,
          pool ? long(c.selection.pool_size) : 0,
          scenario,
          to_string(c.model.kind)};
}

std::string results_header() {
  return "method,mode,batch,pool,rep,iteration,n_train,position_mm,angular_rad,geodesic_deg,travel_"
         "deg,validation_mm,uncertainty,stopped_by,scenario,model\n";
}
std::string timing_header() {
  return "method,mode,batch,pool,rep,iteration,select_s,label_s,train_s,eval_s,scenario,model\n";
}

std::string results_rows(const CellKey& key, const std::vector<IterationRecord>& records) {
  std::string s;
  for (const auto& r : records)
    s += prefix(key, r) + std::to_string(r.n_train) + "," + exact_number(r.errors.position_mm) +
         "," + exact_number(r.errors.angular_rad) + "," + exact_number(r.errors.geodesic_deg) +
         "," + exact_number(r.travel_deg) + "," + exact_number(r.validation_mm) + "," +
         exact_number(r.uncertainty) + "," + r.stopped_by + suffix(key);
  return s;
}

std::string timing_rows(const CellKey& key, const std::vector<IterationRecord>& records) {
  std::string s;
  for (const auto& r : records)
    s += prefix(key, r) + exact_number(r.seconds_select) + "," + exact_number(r.seconds_label) +
         "," + exact_number(r.seconds_train) + "," + exact_number(r.seconds_eval) + suffix(key);
  return s;
}

}  // namespace alcal
