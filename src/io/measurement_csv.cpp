#include "alcal/io/measurement_csv.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/core/units.hpp"
#include "alcal/io/csv.hpp"

namespace alcal {

namespace {}

double length_unit_scale(const std::string& unit) {
  if (unit == "mm") return 1;
  if (unit == "m") return 1000;
  if (unit == "in") return 25.4;
  throw ConfigError("length unit '" + unit + "': expected mm, m or in");
}

namespace {

// The columns a measurement file may hold besides the joints.
const char* const kMeasurementColumns[] = {"x",        "y",         "z",      "qw",     "qx",
                                           "qy",       "qz",        "target", "config", "station",
                                           "sigma_mm", "sigma_deg", "time_s"};

// `text` with the cells of the columns no measurement reads set to 0: a log's text columns
// (names, timestamps) are left unread instead of failing as non-numbers. Lines and column
// positions stay as they were, so errors still name them.
std::string without_unread_text(const std::string& text, const MeasurementReadOptions& o) {
  std::istringstream in(text);
  std::string line, out;
  std::vector<bool> unread;
  bool header = true;
  while (std::getline(in, line)) {
    const bool cr = !line.empty() && line.back() == '\r';
    if (cr) line.pop_back();
    std::vector<std::string> cells;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      cells.push_back(
          line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (header && line.find_first_not_of(" \t") != std::string::npos) {
      header = false;
      for (std::string name : cells) {
        while (!name.empty() && (name.front() == ' ' || name.front() == '\t')) name.erase(0, 1);
        while (!name.empty() && (name.back() == ' ' || name.back() == '\t')) name.pop_back();
        bool read = std::find(std::begin(kMeasurementColumns), std::end(kMeasurementColumns),
                              name) != std::end(kMeasurementColumns);
        read |= std::find(o.joint_names.begin(), o.joint_names.end(), name) != o.joint_names.end();
        read |= name.size() > 1 && name[0] == 'q' &&
                name.find_first_not_of("0123456789", 1) == std::string::npos;
        unread.push_back(!read);
      }
    } else if (!header && cells.size() == unread.size()) {
      for (std::size_t c = 0; c < cells.size(); ++c)
        if (unread[c]) cells[c] = "0";
    }
    for (std::size_t c = 0; c < cells.size(); ++c) out += (c ? "," : "") + cells[c];
    out += "\n";
  }
  return out;
}

}  // namespace

MeasurementFile parse_measurements(const std::string& text, const std::string& source,
                                   const MeasurementReadOptions& o) {
  const CsvTable t = parse_csv(without_unread_text(text, o), source);
  std::map<std::string, Eigen::Index> column;
  for (std::size_t i = 0; i < t.header.size(); ++i) column[t.header[i]] = Eigen::Index(i);
  const auto has = [&](const std::string& name) { return column.count(name) > 0; };
  const auto header_error = [&](const std::string& msg) {
    return FileError(source + ":1: " + msg);
  };
  // The joint columns: q0… or the robot's joint names.
  std::vector<Eigen::Index> joint_col;
  const bool by_q = has("q0");
  for (int j = 0; j < o.dof; ++j) {
    const std::string q = "q" + std::to_string(j);
    const std::string name =
        by_q || std::size_t(j) >= o.joint_names.size() ? q : o.joint_names[std::size_t(j)];
    if (!has(name))
      throw header_error("missing joint column '" + name + "' (the robot has " +
                         std::to_string(o.dof) + " joints: q0..q" + std::to_string(o.dof - 1) +
                         (o.joint_names.empty() ? "" : " or the joint names") + ")");
    joint_col.push_back(column[name]);
  }
  if (by_q && has("q" + std::to_string(o.dof)))
    throw header_error("column 'q" + std::to_string(o.dof) + "': the robot has " +
                       std::to_string(o.dof) + " joints");
  for (const char* c : {"x", "y", "z"})
    if (!has(c)) throw header_error(std::string("missing column '") + c + "'");
  int quaternion_columns = 0;
  for (const char* c : {"qw", "qx", "qy", "qz"}) quaternion_columns += has(c);
  if (quaternion_columns != 0 && quaternion_columns != 4)
    throw header_error("a pose target needs all of qw,qx,qy,qz");
  MeasurementFile out;
  MeasurementSet& m = out.set;
  m.source = source;
  m.kind = quaternion_columns ? TargetKind::Pose : TargetKind::Point;
  std::vector<std::string> used = {"x",       "y",        "z",         "target", "config",
                                   "station", "sigma_mm", "sigma_deg", "time_s"};
  if (m.kind == TargetKind::Pose) used.insert(used.end(), {"qw", "qx", "qy", "qz"});
  for (Eigen::Index c : joint_col) used.push_back(t.header[std::size_t(c)]);
  for (const std::string& h : t.header)
    if (std::find(used.begin(), used.end(), h) == used.end()) out.unused_columns.push_back(h);

  const Eigen::Index N = t.values.cols();
  if (N == 0) throw FileError(source + ": no measurement rows");
  m.Q.resize(o.dof, N);
  m.Y.resize(m.kind == TargetKind::Pose ? 7 : 3, N);
  m.sigma_mm = Eigen::VectorXd::Zero(N);
  m.sigma_deg = Eigen::VectorXd::Zero(N);
  m.line = t.lines;
  const auto at = [&](Eigen::Index r, const std::string& name) {
    return source + ":" + std::to_string(t.lines[std::size_t(r)]) + ": column '" + name + "': ";
  };
  const auto id = [&](Eigen::Index r, const char* name) {
    if (!has(name)) return 0;
    const double v = t.values(column[name], r);
    if (v < 0 || v != std::floor(v) || v > 1e9)
      throw FileError(at(r, name) + "must be a whole number >= 0");
    return int(v);
  };
  int config = -1;
  std::map<int, Eigen::Index> first_row;  // of each config id
  for (Eigen::Index r = 0; r < N; ++r) {
    for (int j = 0; j < o.dof; ++j) m.Q(j, r) = t.values(joint_col[std::size_t(j)], r) * kDeg;
    for (int a = 0; a < 3; ++a)
      m.Y(a, r) = t.values(column[std::string(1, "xyz"[a])], r) * o.length_scale;
    if (m.kind == TargetKind::Pose) {
      Eigen::Vector4d q(t.values(column["qw"], r), t.values(column["qx"], r),
                        t.values(column["qy"], r), t.values(column["qz"], r));
      if (std::abs(q.norm() - 1) > 1e-3) {
        char b[64];
        std::snprintf(b, sizeof b, "%.6g", q.norm());
        throw FileError(source + ":" + std::to_string(t.lines[std::size_t(r)]) +
                        ": the quaternion qw,qx,qy,qz has length " + b + ", not 1");
      }
      m.Y.col(r).tail<4>() = q.normalized();
    }
    for (const char* s : {"sigma_mm", "sigma_deg"})
      if (has(s) && t.values(column[s], r) < 0) throw FileError(at(r, s) + "must be >= 0");
    if (has("sigma_mm")) m.sigma_mm[r] = t.values(column["sigma_mm"], r);  // mm whatever the unit
    if (has("sigma_deg")) m.sigma_deg[r] = t.values(column["sigma_deg"], r);
    m.target.push_back(id(r, "target"));
    m.station.push_back(id(r, "station"));
    if (has("config")) {
      m.config.push_back(id(r, "config"));
      const auto [first, inserted] = first_row.emplace(m.config.back(), r);
      if (!inserted && m.Q.col(first->second) != m.Q.col(r))
        throw FileError(source + ":" + std::to_string(t.lines[std::size_t(r)]) + ": config " +
                        std::to_string(m.config.back()) + " has other joint values than on line " +
                        std::to_string(t.lines[std::size_t(first->second)]));
    } else {
      if (r == 0 || m.Q.col(r) != m.Q.col(r - 1)) ++config;
      m.config.push_back(config);
    }
  }
  return out;
}

MeasurementFile read_measurements(const std::string& path, const MeasurementReadOptions& o) {
  return parse_measurements(read_file(path), path, o);
}

std::string format_measurements(const MeasurementSet& m) {
  std::vector<std::string> header;
  for (int j = 0; j < m.dof(); ++j) header.push_back("q" + std::to_string(j));
  header.insert(header.end(), {"config", "station", "target", "x", "y", "z"});
  if (m.kind == TargetKind::Pose) header.insert(header.end(), {"qw", "qx", "qy", "qz"});
  header.push_back("sigma_mm");
  if (m.kind == TargetKind::Pose) header.push_back("sigma_deg");
  Eigen::MatrixXd v(Eigen::Index(header.size()), m.size());
  for (Eigen::Index r = 0; r < m.size(); ++r) {
    Eigen::Index c = 0;
    for (int j = 0; j < m.dof(); ++j) v(c++, r) = m.Q(j, r) / kDeg;
    v(c++, r) = m.config[std::size_t(r)];
    v(c++, r) = m.station[std::size_t(r)];
    v(c++, r) = m.target[std::size_t(r)];
    for (Eigen::Index a = 0; a < m.Y.rows(); ++a) v(c++, r) = m.Y(a, r);
    v(c++, r) = m.sigma_mm.size() ? m.sigma_mm[r] : 0.0;
    if (m.kind == TargetKind::Pose) v(c++, r) = m.sigma_deg.size() ? m.sigma_deg[r] : 0.0;
  }
  return format_csv(header, v);
}

std::string format_picked_configurations(const std::vector<int>& ids, const Eigen::MatrixXd& Q) {
  if (Eigen::Index(ids.size()) != Q.cols())
    throw ConfigError("format_picked_configurations: " + std::to_string(ids.size()) + " ids, " +
                      std::to_string(Q.cols()) + " configurations");
  std::vector<std::string> header = {"config"};
  for (Eigen::Index j = 0; j < Q.rows(); ++j) header.push_back("q" + std::to_string(j));
  Eigen::MatrixXd v(Q.rows() + 1, Q.cols());
  for (Eigen::Index c = 0; c < Q.cols(); ++c) {
    v(0, c) = ids[std::size_t(c)];
    v.col(c).tail(Q.rows()) = Q.col(c) / kDeg;
  }
  return format_csv(header, v);
}

}  // namespace alcal
