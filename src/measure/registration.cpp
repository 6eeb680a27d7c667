#include "alcal/measure/registration.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <set>

#include "alcal/core/error.hpp"
#include "median.hpp"

namespace alcal {

namespace {

// The rotation nearest to M (Frobenius), by SVD.
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& M) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

}  // namespace

Pose fit_rigid_transform(const Eigen::Matrix3Xd& from, const Eigen::Matrix3Xd& to,
                         const Eigen::VectorXd& w) {
  const Eigen::VectorXd weights = w.size() ? w : Eigen::VectorXd::Ones(from.cols());
  const double total = weights.sum();
  const Eigen::Vector3d cf = from * weights / total, ct = to * weights / total;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < from.cols(); ++i)
    H += weights[i] * (to.col(i) - ct) * (from.col(i) - cf).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H);
  const Eigen::Vector3d s = svd.singularValues();
  if (!(s[1] > 1e-9 * s[0]))
    throw ConfigError("the measured points lie on a line: no frame can be registered");
  Pose T;
  T.R = nearest_rotation(H);
  T.t = ct - T.R * cf;
  return T;
}

Registration register_cell(const SerialChain& chain, const MeasurementSet& m,
                           const SensorCell& start) {
  const Eigen::Index M = m.size();
  std::vector<Pose> tips(static_cast<std::size_t>(M));
  for (Eigen::Index r = 0; r < M; ++r) tips[std::size_t(r)] = chain.forward(m.Q.col(r).data());
  Registration out;
  out.cell = start;
  SensorCell& cell = out.cell;
  std::vector<char> inlier(std::size_t(M), 1);
  std::vector<double> distance(std::size_t(M), 0.0);
  const auto station_rows = [&](int s) {
    std::vector<Eigen::Index> rows;
    for (Eigen::Index r = 0; r < M; ++r)
      if (m.station[std::size_t(r)] == s && inlier[std::size_t(r)]) rows.push_back(r);
    return rows;
  };
  for (const SensorStation& s : cell.stations) {
    if (s.state != BlockState::Unknown) continue;
    std::set<int> configs;
    for (Eigen::Index r = 0; r < M; ++r)
      if (m.station[std::size_t(r)] == s.station) configs.insert(m.config[std::size_t(r)]);
    if (configs.size() < 3)
      throw ConfigError(m.source + ": station " + std::to_string(s.station) + " has " +
                        std::to_string(configs.size()) +
                        " configurations; registering its frame needs at least 3");
  }
  for (int round = 0; round < 30; ++round) {
    for (SensorStation& s : cell.stations) {
      if (s.state != BlockState::Unknown) continue;
      const auto rows = station_rows(s.station);
      Eigen::Matrix3Xd from(3, Eigen::Index(rows.size())), to(3, Eigen::Index(rows.size()));
      for (std::size_t k = 0; k < rows.size(); ++k) {
        const Eigen::Index r = rows[k];
        from.col(Eigen::Index(k)) = m.Y.col(r).head<3>();
        to.col(Eigen::Index(k)) =
            predicted_in_base(*cell.target(m.target[std::size_t(r)]), tips[std::size_t(r)]).t;
      }
      try {
        s.base_from_sensor = fit_rigid_transform(from, to);
      } catch (const ConfigError& e) {
        throw ConfigError(m.source + ": station " + std::to_string(s.station) + ": " + e.what());
      }
    }
    // Each unknown target's offset: a linear least-squares solve given the stations.
    for (Target& t : cell.targets) {
      if (t.state != BlockState::Unknown) continue;
      Eigen::Vector3d sum_t = Eigen::Vector3d::Zero();
      Eigen::Matrix3d sum_R = Eigen::Matrix3d::Zero();
      int n = 0;
      for (Eigen::Index r = 0; r < M; ++r) {
        if (m.target[std::size_t(r)] != t.id || !inlier[std::size_t(r)]) continue;
        const Pose y = measured_in_base(cell, m, r);
        const Pose link = t.link == TargetLink::Base ? Pose{} : tips[std::size_t(r)];
        sum_t += link.R.transpose() * (y.t - link.t);
        sum_R += link.R.transpose() * y.R;
        ++n;
      }
      if (n == 0) continue;
      t.offset.t = sum_t / n;
      if (t.kind == TargetKind::Pose) t.offset.R = nearest_rotation(sum_R);
    }
    for (Eigen::Index r = 0; r < M; ++r) {
      const Pose y = measured_in_base(cell, m, r);
      distance[std::size_t(r)] =
          (predicted_in_base(*cell.target(m.target[std::size_t(r)]), tips[std::size_t(r)]).t - y.t)
              .norm();
    }
    // Trim: keep the rows within 3 medians (a few gross rows cannot pull the frames).
    const double med = median(distance);
    std::vector<char> next(static_cast<std::size_t>(M));
    for (Eigen::Index r = 0; r < M; ++r)
      next[std::size_t(r)] = distance[std::size_t(r)] <= std::max(3 * med, 1e-9) ? 1 : 0;
    const bool unchanged = next == inlier;
    inlier = next;
    if (unchanged && round > 0) break;
  }
  double sum = 0;
  int n = 0;
  for (Eigen::Index r = 0; r < M; ++r)
    if (inlier[std::size_t(r)]) {
      sum += distance[std::size_t(r)] * distance[std::size_t(r)];
      ++n;
    }
  out.inliers = n;
  out.rms_mm = n ? std::sqrt(sum / n) : 0.0;
  out.median_mm = median(distance);
  return out;
}

}  // namespace alcal
