#pragma once
// The observability report of an identification from measurements, as JSON (what
// `alcal identify` writes beside the identified robot), and the per-target errors as CSV.
#include <string>
#include <vector>

#include "alcal/io/sensor_cell_file.hpp"
#include "alcal/measure/cell_identification.hpp"
#include "alcal/measure/target_errors.hpp"

namespace alcal {

// Rank, condition, O1, the singular values, every parameter with its role, change and
// σ, the unidentifiable directions by name, the joints that never moved and the rejected
// rows (by file and line of `m`).
std::string observability_json(const CellIdentificationResult& r, const MeasurementSet& m);

// target,n,mean_mm,rms_mm,p95_mm,max_mm,mean_deg,p95_deg,max_deg (nan for point targets).
std::string format_target_errors(const std::vector<TargetErrorSummary>& rows);

// The identified cell as `identify --cell-out` writes it: every block known, with its
// outcome and standard deviations, under a header naming alcal's version and `source`.
std::string identified_cell_text(const CellIdentificationResult& r, const std::string& source);

// "held by the gauge", "joint never moves", "estimated", …
const char* parameter_role_name(ParameterRole role);

}  // namespace alcal
