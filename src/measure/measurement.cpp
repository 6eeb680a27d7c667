#include "alcal/measure/measurement.hpp"

#include <algorithm>
#include <map>
#include <set>

#include "alcal/core/error.hpp"

namespace alcal {

const char* target_kind_name(TargetKind kind) {
  return kind == TargetKind::Point ? "point" : "pose";
}

int residual_rows(TargetKind kind) { return kind == TargetKind::Point ? 3 : 6; }

std::string MeasurementSet::where(Eigen::Index r) const {
  const int l = line.empty() ? 0 : line[std::size_t(r)];
  return l > 0 ? source + ":" + std::to_string(l) : source + " row " + std::to_string(r + 1);
}

MeasurementSet measurement_rows(const MeasurementSet& m, const std::vector<Eigen::Index>& rows) {
  MeasurementSet out;
  out.kind = m.kind;
  out.source = m.source;
  const auto n = Eigen::Index(rows.size());
  out.Q.resize(m.Q.rows(), n);
  out.Y.resize(m.Y.rows(), n);
  out.sigma_mm.resize(n);
  out.sigma_deg.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Index r = rows[std::size_t(k)];
    out.Q.col(k) = m.Q.col(r);
    out.Y.col(k) = m.Y.col(r);
    out.sigma_mm[k] = m.sigma_mm.size() ? m.sigma_mm[r] : 0.0;
    out.sigma_deg[k] = m.sigma_deg.size() ? m.sigma_deg[r] : 0.0;
    out.target.push_back(m.target[std::size_t(r)]);
    out.config.push_back(m.config[std::size_t(r)]);
    out.station.push_back(m.station[std::size_t(r)]);
    out.line.push_back(m.line.empty() ? 0 : m.line[std::size_t(r)]);
  }
  return out;
}

void append_rows(MeasurementSet& to, const MeasurementSet& more) {
  if (more.size() == 0) return;
  if (to.size() == 0) {
    const std::string source = to.source.empty() ? more.source : to.source;
    to = more;
    to.source = source;
    return;
  }
  if (to.kind != more.kind || to.Q.rows() != more.Q.rows())
    throw ConfigError(more.source + ": rows of another kind or joint count than " + to.source);
  const Eigen::Index n = to.size(), k = more.size();
  auto grow = [&](auto& a, const auto& b) {
    a.conservativeResize(Eigen::NoChange, n + k);
    a.rightCols(k) = b;
  };
  grow(to.Q, more.Q);
  grow(to.Y, more.Y);
  auto grow_vector = [&](Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    Eigen::VectorXd c = Eigen::VectorXd::Zero(n + k);
    if (a.size()) c.head(n) = a;
    if (b.size()) c.tail(k) = b;
    a = c;
  };
  grow_vector(to.sigma_mm, more.sigma_mm);
  grow_vector(to.sigma_deg, more.sigma_deg);
  to.target.insert(to.target.end(), more.target.begin(), more.target.end());
  to.config.insert(to.config.end(), more.config.begin(), more.config.end());
  to.station.insert(to.station.end(), more.station.begin(), more.station.end());
  std::vector<int> line = more.line;
  line.resize(std::size_t(k), 0);
  to.line.resize(std::size_t(n), 0);
  to.line.insert(to.line.end(), line.begin(), line.end());
}

std::vector<int> configuration_ids(const MeasurementSet& m) {
  std::vector<int> ids;
  std::set<int> seen;
  for (int c : m.config)
    if (seen.insert(c).second) ids.push_back(c);
  return ids;
}

Eigen::MatrixXd configuration_joints(const MeasurementSet& m, const std::vector<int>& configs) {
  std::map<int, Eigen::Index> first_row;
  for (Eigen::Index r = 0; r < m.size(); ++r) first_row.emplace(m.config[std::size_t(r)], r);
  Eigen::MatrixXd Q(m.dof(), Eigen::Index(configs.size()));
  for (std::size_t i = 0; i < configs.size(); ++i) {
    const auto it = first_row.find(configs[i]);
    if (it == first_row.end())
      throw ConfigError(m.source + ": no configuration " + std::to_string(configs[i]));
    Q.col(Eigen::Index(i)) = m.Q.col(it->second);
  }
  return Q;
}

std::vector<int> unmeasured_configurations(const MeasurementSet& log,
                                           const MeasurementSet& measured) {
  const std::vector<int> ids = configuration_ids(log);
  const Eigen::MatrixXd Q = configuration_joints(log, ids);
  std::vector<int> out;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    bool seen = false;
    for (Eigen::Index r = 0; r < measured.size() && !seen; ++r)
      seen = measured.Q.rows() == Q.rows() &&
             (measured.Q.col(r) - Q.col(Eigen::Index(i))).cwiseAbs().maxCoeff() <= 1e-9;
    if (!seen) out.push_back(ids[i]);
  }
  return out;
}

MeasurementSet measurement_configs(const MeasurementSet& m, const std::vector<int>& configs) {
  const std::set<int> wanted(configs.begin(), configs.end());
  std::vector<Eigen::Index> rows;
  for (Eigen::Index r = 0; r < m.size(); ++r)
    if (wanted.count(m.config[std::size_t(r)])) rows.push_back(r);
  return measurement_rows(m, rows);
}

}  // namespace alcal
