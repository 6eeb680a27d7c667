#include "alcal/select/measurement_features.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "alcal/core/error.hpp"
#include "alcal/measure/cell_identification.hpp"

namespace alcal {

void validate(const MeasurementDesign& d) {
  if (!d.chain || !d.cell) throw ConfigError("measurement design: no kinematic or cell estimate");
  if (d.targets.empty()) throw ConfigError("measurement design: no target is measured");
  if (!d.cell->station(d.station))
    throw ConfigError("measurement design: station " + std::to_string(d.station) +
                      " is not in the cell");
  for (int id : d.targets) {
    const Target* t = d.cell->target(id);
    if (!t)
      throw ConfigError("measurement design: target " + std::to_string(id) + " is not in the cell");
    if (t->kind != d.kind)
      throw ConfigError("measurement design: target " + std::to_string(id) + " is a " +
                        target_kind_name(t->kind) + " target, the measurements " +
                        target_kind_name(d.kind) + "s");
  }
  if (!(d.position_sigma_mm > 0) || !(d.rotation_sigma_rad > 0))
    throw ConfigError("measurement design: the noise sigmas must be > 0");
  if (!(d.singular_cutoff > 0 && d.singular_cutoff < 1))
    throw ConfigError("measurement design: singular_cutoff must be in (0, 1)");
}

namespace {

// The median of the positive entries of v, or `fallback` when there are none.
double median_positive(const Eigen::VectorXd& v, double fallback) {
  std::vector<double> x;
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (v[i] > 0) x.push_back(v[i]);
  if (x.empty()) return fallback;
  std::nth_element(x.begin(), x.begin() + std::ptrdiff_t(x.size() / 2), x.end());
  return x[x.size() / 2];
}

}  // namespace

MeasurementDesign design_like(const MeasurementSet& log, double position_sigma_mm,
                              double rotation_sigma_rad) {
  if (log.size() == 0) throw ConfigError(log.source + ": no measurements");
  MeasurementDesign d;
  d.kind = log.kind;
  d.targets = log.target;
  std::sort(d.targets.begin(), d.targets.end());
  d.targets.erase(std::unique(d.targets.begin(), d.targets.end()), d.targets.end());
  d.station = log.station.front();
  d.position_sigma_mm = median_positive(log.sigma_mm, position_sigma_mm);
  constexpr double kRadPerDeg = 3.14159265358979323846 / 180;
  d.rotation_sigma_rad =
      median_positive(log.sigma_deg, rotation_sigma_rad / kRadPerDeg) * kRadPerDeg;
  return d;
}

MeasurementFeatures::MeasurementFeatures(const MeasurementDesign& d, const Eigen::MatrixXd& basis_q)
    : d_(d) {
  validate(d);
  const SerialChain& chain = *d.chain;
  if (basis_q.rows() != chain.dof() || basis_q.cols() < 1)
    throw ConfigError("measurement features: the basis sample must be " +
                      std::to_string(chain.dof()) + " x m with m >= 1, got " +
                      std::to_string(basis_q.rows()) + " x " + std::to_string(basis_q.cols()));
  IdentificationOptions io;
  io.include_fixed_links = d.include_fixed_links;
  params_ = identified_parameters(chain, io);
  rows_ = Eigen::Index(d.targets.size()) * residual_rows(d.kind);
  // A joint that never moves is held at its mean, as identification holds it: its jitter
  // would otherwise look like information about its zero.
  still_.setConstant(chain.dof(), std::numeric_limits<double>::quiet_NaN());
  for (int j = 0; j < chain.dof(); ++j)
    if (basis_q.row(j).maxCoeff() - basis_q.row(j).minCoeff() <
        d.still_joint_deg * 3.14159265358979323846 / 180)
      still_[j] = basis_q.row(j).mean();
  const Eigen::MatrixXd J = jacobian(basis_q);
  if (!J.allFinite())
    throw ConfigError(
        "measurement features: the measurement Jacobian at the current estimate is "
        "not finite");
  // Column scaling makes millimetres, radians and a sensor metres away comparable before
  // the cutoff decides which directions are unidentifiable; the basis is then the
  // orthonormal complement of those directions in the parameters' own units, so that
  // the features of a pose target in a known cell are the pose features (jacobian_features.hpp)
  // up to a rotation of the basis.
  const Eigen::Index P = J.cols();
  Eigen::VectorXd scale = J.colwise().norm().transpose();
  for (Eigen::Index c = 0; c < P; ++c) scale[c] = scale[c] > 0 ? 1 / scale[c] : 1;
  // The SVD of the triangular factor of a QR: the same singular values and right vectors as
  // the tall Jacobian's, and a one-sided Jacobi SVD of a small square matrix (Eigen's
  // divide-and-conquer SVD crashed here on a rank-deficient Jacobian of the iCub arm).
  const Eigen::MatrixXd Js = J * scale.asDiagonal();
  Eigen::MatrixXd square = Js;
  if (Js.rows() > P) {
    const Eigen::HouseholderQR<Eigen::MatrixXd> factor(Js);
    square = factor.matrixQR().topRows(P).triangularView<Eigen::Upper>();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(square, Eigen::ComputeFullV);
  const Eigen::VectorXd& s = svd.singularValues();
  Eigen::Index r = 0;
  while (r < s.size() && s[r] > d.singular_cutoff * s[0]) ++r;
  const Eigen::MatrixXd null = scale.asDiagonal() * svd.matrixV().rightCols(P - r);
  if (null.cols() == 0) {
    B_ = Eigen::MatrixXd::Identity(P, P);
  } else {
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(null);
    B_ = Eigen::MatrixXd(qr.householderQ()).rightCols(r);
  }
}

bool MeasurementFeatures::by_beam() const { return d_.cell->station(d_.station)->noise.any(); }

Eigen::MatrixXd MeasurementFeatures::jacobian(const Eigen::MatrixXd& Q, bool by_beam) const {
  const SerialChain& chain = *d_.chain;
  const SensorCell& cell = *d_.cell;
  const Pose sensor_from_base = cell.station(d_.station)->base_from_sensor.inverse();
  const Eigen::Index T = Eigen::Index(d_.targets.size()), n = Q.cols();
  // The rows each configuration would yield, measured where the estimates predict them:
  // the Jacobian does not depend on the measured values but through the lever arm of the
  // station's rotation, which the prediction gives to first order.
  MeasurementSet m;
  m.kind = d_.kind;
  m.Q.resize(chain.dof(), n * T);
  m.Y.resize(d_.kind == TargetKind::Pose ? 7 : 3, n * T);
  m.source = "the candidate configurations";
  for (Eigen::Index c = 0; c < n; ++c) {
    Eigen::VectorXd q = Q.col(c);
    for (int j = 0; j < chain.dof(); ++j)
      if (!std::isnan(still_[j])) q[j] = still_[j];
    const Pose tip = chain.forward(q.data());
    for (Eigen::Index t = 0; t < T; ++t) {
      const Eigen::Index row = c * T + t;
      const int id = d_.targets[std::size_t(t)];
      const Pose seen = sensor_from_base.compose(predicted_in_base(*cell.target(id), tip));
      m.Q.col(row) = q;
      if (d_.kind == TargetKind::Pose)
        m.Y.col(row) = pose_vector(seen);
      else
        m.Y.col(row) = seen.t;
      m.target.push_back(id);
      m.config.push_back(int(c));
      m.station.push_back(d_.station);
    }
  }
  m.sigma_mm.setZero(n * T);
  m.sigma_deg.setZero(n * T);
  m.line.assign(std::size_t(n * T), 0);
  Eigen::MatrixXd J = linearize_measurements(chain, m, cell, params_).jacobian;
  // Known blocks are not estimated: their columns carry no information.
  Eigen::Index column = Eigen::Index(params_.size());
  for (const SensorStation& st : cell.stations) {
    if (st.state == BlockState::Known) J.middleCols(column, 6).setZero();
    column += 6;
  }
  for (const Target& t : cell.targets) {
    const Eigen::Index size = t.kind == TargetKind::Pose ? 6 : 3;
    if (t.state == BlockState::Known) J.middleCols(column, size).setZero();
    column += size;
  }
  // Whitened as identification whitens: with a tracker's beam model by each point's own
  // covariance (the design's σ its total, the model its shape), else by σ per axis.
  const int k = residual_rows(d_.kind);
  const SensorStation& station = *cell.station(d_.station);
  const double variance = d_.position_sigma_mm * d_.position_sigma_mm;
  const double unexplained = std::max(0.0, d_.unexplained_mm * d_.unexplained_mm - variance);
  for (Eigen::Index r = 0; r < n * T; ++r) {
    if (by_beam && station.noise.any()) {
      const Eigen::Vector3d y = m.Y.col(r).head<3>();
      const double isotropic =
          std::max(0.0, variance - station.noise.mean_variance(y.norm())) + unexplained;
      const Eigen::Matrix3d w =
          station.noise.whitening(y, isotropic) * station.base_from_sensor.R.transpose();
      J.middleRows(r * k, 3) = (w * J.middleRows(r * k, 3)).eval();
    } else {
      J.middleRows(r * k, 3) /= d_.position_sigma_mm;
    }
    if (k == 6) J.middleRows(r * k + 3, 3) /= d_.rotation_sigma_rad;
  }
  return J;
}

Eigen::MatrixXd MeasurementFeatures::block(const double* q) const {
  const Eigen::Map<const Eigen::VectorXd> column(q, d_.chain->dof());
  return jacobian(column) * B_;
}

BlockFeatures MeasurementFeatures::features(const Eigen::MatrixXd& Q, int threads,
                                            bool by_beam) const {
  if (Q.rows() != d_.chain->dof())
    throw ConfigError("measurement features: configurations have " + std::to_string(Q.rows()) +
                      " joints, the robot " + std::to_string(d_.chain->dof()));
  BlockFeatures f;
  f.rows_per_candidate = rows_;
  f.Phi.resize(rows_ * Q.cols(), B_.cols());
  // Chunks of configurations, each linearized at once (a chunk's rows are contiguous).
  constexpr Eigen::Index kChunk = 64;
  const Eigen::Index chunks = (Q.cols() + kChunk - 1) / kChunk;
  (void)threads;  // unused without OpenMP
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
  for (Eigen::Index c = 0; c < chunks; ++c) {
    const Eigen::Index lo = c * kChunk, count = std::min(kChunk, Q.cols() - lo);
    f.Phi.middleRows(lo * rows_, count * rows_) = jacobian(Q.middleCols(lo, count), by_beam) * B_;
  }
  return f;
}

LackOfFit measurement_lack_of_fit(const MeasurementDesign& d, Eigen::Index parameters) {
  validate(d);
  LackOfFit out;
  if (!d.measured || d.measured->size() == 0) return out;
  const MeasurementSet& m = *d.measured;
  const bool pose = m.kind == TargetKind::Pose;
  // Each group (3 position rows a measurement, and 3 rotation rows for a pose) carries
  // its share of the parameters.
  const double dof = 3.0 * double(m.size()) - (pose ? 0.5 : 1.0) * double(parameters);
  out.degrees_of_freedom = dof;
  if (!(dof > 0)) return out;
  double position = 0, rotation = 0;
  for (Eigen::Index r = 0; r < m.size(); ++r) {
    const Target* t = d.cell->target(m.target[std::size_t(r)]);
    if (!t || !d.cell->station(m.station[std::size_t(r)]))
      throw ConfigError(m.where(r) + ": its target or station is not in the cell estimate");
    const Pose pred = predicted_in_base(*t, d.chain->forward(m.Q.col(r).data()));
    const Pose meas = measured_in_base(*d.cell, m, r);
    position += (pred.t - meas.t).squaredNorm();
    if (pose) {
      const double angle = Eigen::AngleAxisd(pred.R * meas.R.transpose()).angle();
      rotation += angle * angle;
    }
    if (!std::isfinite(position) || !std::isfinite(rotation))
      throw ConfigError(m.where(r) + ": the residual is not finite");
  }
  out.position = position / (d.position_sigma_mm * d.position_sigma_mm) / dof;
  // Point targets carry no rotation: at the noise level by definition.
  out.rotation = pose ? rotation / (d.rotation_sigma_rad * d.rotation_sigma_rad) / dof : 1.0;
  return out;
}

}  // namespace alcal
