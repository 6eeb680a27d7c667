#include "alcal/io/identification_report.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "alcal/io/exact_number.hpp"
#include "alcal/io/json_value.hpp"
#include "alcal/version.hpp"

namespace alcal {

const char* parameter_role_name(ParameterRole role) {
  switch (role) {
    case ParameterRole::Estimated:
      return "estimated";
    case ParameterRole::HeldGauge:
      return "held: gauge";
    case ParameterRole::HeldStillJoint:
      return "held: joint never moves";
    case ParameterRole::HeldDuplicate:
      return "held: duplicates the joint zero or the next origin";
    case ParameterRole::HeldNoLoad:
      return "held: no load on the measured configurations";
    default:
      return "held: kinematics held";
  }
}

std::string observability_json(const CellIdentificationResult& r, const MeasurementSet& m) {
  const Observability& o = r.observability;
  std::ostringstream s;
  s << "{\n  \"rank\": " << o.rank << ",\n  \"parameters\": " << o.parameters
    << ",\n  \"measurements\": " << o.measurements << ",\n  \"residual_rows\": " << o.rows
    << ",\n  \"condition_number\": " << json_number(o.condition)
    << ",\n  \"o1\": " << json_number(o.o1) << ",\n  \"singular_values\": [";
  for (Eigen::Index k = 0; k < o.singular_values.size(); ++k)
    s << (k ? ", " : "") << json_number(o.singular_values[k]);
  s << "],\n  \"unidentifiable_directions\": [";
  for (std::size_t d = 0; d < o.unidentifiable.size(); ++d) {
    s << (d ? "," : "") << "\n    {";
    for (std::size_t k = 0; k < o.unidentifiable[d].size(); ++k)
      s << (k ? ", " : "") << json_quoted(o.unidentifiable[d][k].first) << ": "
        << json_number(o.unidentifiable[d][k].second);
    s << "}";
  }
  s << (o.unidentifiable.empty() ? "" : "\n  ") << "],\n  \"still_joints\": [";
  for (std::size_t j = 0; j < r.still_joints.size(); ++j) s << (j ? ", " : "") << r.still_joints[j];
  s << "],\n  \"parameters_detail\": [";
  for (std::size_t k = 0; k < r.parameters.size(); ++k) {
    const ParameterReport& p = r.parameters[k];
    s << (k ? "," : "") << "\n    {\"name\": " << json_quoted(p.name)
      << ", \"block\": " << json_quoted(p.block)
      << ", \"role\": " << json_quoted(parameter_role_name(p.role));
    if (p.role == ParameterRole::Estimated) {
      s << ", \"identifiable\": " << (p.identifiable ? "true" : "false");
      if (p.block == "kinematic") s << ", \"change\": " << json_number(p.change);
      if (p.identifiable) s << ", \"std\": " << json_number(p.std);
    }
    s << "}";
  }
  s << "\n  ],\n  \"rejected_rows\": [";
  for (std::size_t k = 0; k < r.rejected.size(); ++k) {
    const RejectedRow& row = r.rejected[k];
    s << (k ? "," : "") << "\n    {\"where\": " << json_quoted(m.where(row.row))
      << ", \"residual_mm\": " << json_number(row.residual_mm)
      << ", \"residual_deg\": " << json_number(row.residual_deg)
      << ", \"sigmas\": " << json_number(row.sigmas) << "}";
  }
  s << (r.rejected.empty() ? "" : "\n  ")
    << "],\n  \"residual_scale_mm\": " << json_number(r.residual_scale_mm)
    << ",\n  \"rms_mm\": " << json_number(r.rms_mm)
    << ",\n  \"rms_deg\": " << json_number(r.rms_deg)
    << ",\n  \"registration_median_mm\": " << json_number(r.registration.median_mm)
    << ",\n  \"predicted_rms_mm\": " << json_number(r.predicted_rms_mm) << "\n}\n";
  return s.str();
}

std::string identified_cell_text(const CellIdentificationResult& r, const std::string& source) {
  SensorCell written = r.cell;
  // What was estimated is now known; what was not (not measured) stays as it was given.
  for (auto& s : written.stations)
    if (s.outcome != BlockOutcome::Given || s.state == BlockState::Known)
      s.state = BlockState::Known;
  for (auto& t : written.targets)
    if (t.outcome != BlockOutcome::Given || t.state == BlockState::Known)
      t.state = BlockState::Known;
  return format_sensor_cell(written, "identified by alcal " + std::string(ALCAL_VERSION) +
                                         " identify from " + source +
                                         "\nstate known: the values identified; std_mm and "
                                         "std_deg their standard deviations");
}

std::string format_target_errors(const std::vector<TargetErrorSummary>& rows) {
  std::string out = "target,n,mean_mm,rms_mm,p95_mm,max_mm,mean_deg,p95_deg,max_deg\n";
  const auto num = [](double v) { return std::isnan(v) ? std::string("nan") : exact_number(v); };
  for (const TargetErrorSummary& r : rows)
    out += std::to_string(r.target) + "," + std::to_string(r.n) + "," + num(r.mean_mm) + "," +
           num(r.rms_mm) + "," + num(r.p95_mm) + "," + num(r.max_mm) + "," + num(r.mean_deg) + "," +
           num(r.p95_deg) + "," + num(r.max_deg) + "\n";
  return out;
}

}  // namespace alcal
