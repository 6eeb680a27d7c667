#include "alcal/measure/flange_labels.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <map>
#include <string>

#include "alcal/core/error.hpp"

namespace alcal {

namespace {

Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

// A rotation as expensive as this many millimetres per radian: the minimum-norm
// correction of a configuration whose rows leave a rotation free then keeps the chain's.
constexpr double kRotationCostMm = 1e6;

// The flange pose that best explains point rows `rows` of m (targets on the tip) from
// the chain's `flange`: Gauss–Newton on (dt, δω), a minimum-norm step each time.
Pose fit_points(const Pose& flange, const SensorCell& cell, const MeasurementSet& m,
                const std::vector<Eigen::Index>& rows) {
  Eigen::Vector3d dt = Eigen::Vector3d::Zero();
  Eigen::Matrix3d Rc = Eigen::Matrix3d::Identity();
  const auto n = Eigen::Index(rows.size());
  Eigen::MatrixXd J(3 * n, 6);
  Eigen::VectorXd e(3 * n);
  for (int iteration = 0; iteration < 4; ++iteration) {
    for (Eigen::Index k = 0; k < n; ++k) {
      const Eigen::Index r = rows[std::size_t(k)];
      const Eigen::Vector3d o = cell.target(m.target[std::size_t(r)])->offset.t;
      const Eigen::Vector3d p = flange.t + dt + flange.R * Rc * o;
      e.segment<3>(3 * k) = measured_in_base(cell, m, r).t - p;
      J.block<3, 3>(3 * k, 0).setIdentity();
      // d p / d ε for R·Rc·Exp(ε), in the scaled variable ε·kRotationCostMm.
      J.block<3, 3>(3 * k, 3) = -flange.R * Rc * cross_matrix(o) / kRotationCostMm;
    }
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinU | Eigen::ComputeThinV);
    Eigen::VectorXd step = Eigen::VectorXd::Zero(6);
    const Eigen::VectorXd& s = svd.singularValues();
    for (Eigen::Index i = 0; i < s.size(); ++i)
      if (s[i] > 1e-9 * s[0]) step += svd.matrixV().col(i) * (svd.matrixU().col(i).dot(e) / s[i]);
    dt += step.head<3>();
    const Eigen::Vector3d w = step.tail<3>() / kRotationCostMm;
    if (w.norm() > 0) Rc = Rc * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  }
  return {flange.R * Rc, flange.t + dt};
}

// The mean of pose rows `rows` of m (targets on the tip), each composed with its offset's
// inverse: a chordal mean of the rotations.
Pose mean_flange(const SensorCell& cell, const MeasurementSet& m,
                 const std::vector<Eigen::Index>& rows) {
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector4d q = Eigen::Vector4d::Zero();
  for (Eigen::Index r : rows) {
    const Target& target = *cell.target(m.target[std::size_t(r)]);
    const Pose f = measured_in_base(cell, m, r).compose(target.offset.inverse());
    t += f.t;
    Eigen::Vector4d qi = quaternion_from_rotation(f.R);
    if (qi.dot(q) < 0) qi = -qi;
    q += qi;
  }
  return {rotation_from_quaternion(q.normalized()), t / double(rows.size())};
}

}  // namespace

FlangeLabels flange_labels(const SerialChain& chain, const SensorCell& cell,
                           const MeasurementSet& m) {
  std::map<int, std::vector<Eigen::Index>> rows_of;
  std::vector<int> order;
  for (Eigen::Index r = 0; r < m.size(); ++r) {
    const Target* t = cell.target(m.target[std::size_t(r)]);
    if (!t)
      throw ConfigError(m.where(r) + ": target " + std::to_string(m.target[std::size_t(r)]) +
                        " is not in the cell");
    if (!cell.station(m.station[std::size_t(r)]))
      throw ConfigError(m.where(r) + ": station " + std::to_string(m.station[std::size_t(r)]) +
                        " is not in the cell");
    if (t->link != TargetLink::Tip) continue;
    auto& rows = rows_of[m.config[std::size_t(r)]];
    if (rows.empty()) order.push_back(m.config[std::size_t(r)]);
    rows.push_back(r);
  }
  FlangeLabels out;
  out.config = order;
  out.Q.resize(m.dof(), Eigen::Index(order.size()));
  out.Y.resize(7, Eigen::Index(order.size()));
  for (std::size_t c = 0; c < order.size(); ++c) {
    const std::vector<Eigen::Index>& rows = rows_of[order[c]];
    const Eigen::VectorXd q = m.Q.col(rows.front());
    const Pose flange = chain.forward(q.data());
    const Pose label =
        m.kind == TargetKind::Pose ? mean_flange(cell, m, rows) : fit_points(flange, cell, m, rows);
    out.Q.col(Eigen::Index(c)) = q;
    out.Y.col(Eigen::Index(c)) = pose_vector(label);
  }
  return out;
}

}  // namespace alcal
