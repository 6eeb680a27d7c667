#include "alcal/measure/target_errors.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "alcal/core/error.hpp"

namespace alcal {

namespace {

// Nearest-rank percentile of v (not empty).
double nearest_rank(std::vector<double> v, double fraction) {
  std::sort(v.begin(), v.end());
  const auto rank = std::size_t(std::ceil(fraction * double(v.size())));
  return v[std::min(v.size(), std::max<std::size_t>(rank, 1)) - 1];
}

TargetErrorSummary summarize(int target, const std::vector<double>& mm,
                             const std::vector<double>& deg, bool pose) {
  TargetErrorSummary s;
  s.target = target;
  s.n = Eigen::Index(mm.size());
  double sum = 0, sq = 0;
  for (double d : mm) {
    sum += d;
    sq += d * d;
  }
  s.mean_mm = sum / double(mm.size());
  s.rms_mm = std::sqrt(sq / double(mm.size()));
  s.p95_mm = nearest_rank(mm, 0.95);
  s.max_mm = *std::max_element(mm.begin(), mm.end());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.mean_deg = s.p95_deg = s.max_deg = nan;
  if (pose) {
    double a = 0;
    for (double d : deg) a += d;
    s.mean_deg = a / double(deg.size());
    s.p95_deg = nearest_rank(deg, 0.95);
    s.max_deg = *std::max_element(deg.begin(), deg.end());
  }
  return s;
}

}  // namespace

TargetErrors target_errors(const Eigen::MatrixXd& tip_poses, const MeasurementSet& m,
                           const SensorCell& cell) {
  TargetErrors e;
  e.position_mm.resize(m.size());
  e.rotation_deg = Eigen::VectorXd::Zero(m.size());
  for (Eigen::Index r = 0; r < m.size(); ++r) {
    Pose tip;
    tip.t = tip_poses.col(r).head<3>();
    tip.R = rotation_from_quaternion(tip_poses.col(r).tail<4>());
    const Target* t = cell.target(m.target[std::size_t(r)]);
    if (!t)
      throw ConfigError(m.where(r) + ": target " + std::to_string(m.target[std::size_t(r)]) +
                        " is not in the cell");
    const Pose pred = predicted_in_base(*t, tip);
    const Pose meas = measured_in_base(cell, m, r);
    e.position_mm[r] = (pred.t - meas.t).norm();
    if (m.kind == TargetKind::Pose)
      e.rotation_deg[r] =
          Eigen::AngleAxisd(pred.R * meas.R.transpose()).angle() * 180 / 3.14159265358979323846;
  }
  return e;
}

std::vector<TargetErrorSummary> summarize_target_errors(const TargetErrors& e,
                                                        const MeasurementSet& m) {
  const bool pose = m.kind == TargetKind::Pose;
  std::vector<TargetErrorSummary> out;
  const std::set<int> ids(m.target.begin(), m.target.end());
  std::vector<double> all_mm, all_deg;
  for (int id : ids) {
    std::vector<double> mm, deg;
    for (Eigen::Index r = 0; r < m.size(); ++r)
      if (m.target[std::size_t(r)] == id) {
        mm.push_back(e.position_mm[r]);
        deg.push_back(e.rotation_deg[r]);
      }
    out.push_back(summarize(id, mm, deg, pose));
    all_mm.insert(all_mm.end(), mm.begin(), mm.end());
    all_deg.insert(all_deg.end(), deg.begin(), deg.end());
  }
  if (!all_mm.empty()) out.push_back(summarize(-1, all_mm, all_deg, pose));
  return out;
}

}  // namespace alcal
