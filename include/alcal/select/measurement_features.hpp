#pragma once
// The `jacobian` feature map when the cell measures targets in a sensor frame
// (measure/measurement.hpp, measure/cell.hpp) instead of the hand's pose: a
// configuration's block is the Jacobian of the rows it would yield (3 per point target,
// 6 per pose target, one station) with respect to the arm's kinematic parameters and the
// cell's station frames and target offsets, at the current estimate of both, each row
// over its noise σ, in an orthonormal basis of the identifiable combinations. The gauge
// (a sensor frame against the first joint, a target offset against the last) and joints
// that never move in the pool fall out of the basis as the identification holds them.
#include <Eigen/Core>
#include <vector>

#include "alcal/kinematics/dh_identification.hpp"
#include "alcal/kinematics/serial_chain.hpp"
#include "alcal/measure/cell.hpp"
#include "alcal/select/block_features.hpp"
#include "alcal/select/model_robust.hpp"

namespace alcal {

// What the design selectors read of a measurement campaign: the current estimates, what
// each configuration is measured with, and the rows measured so far.
struct MeasurementDesign {
  const SerialChain* chain = nullptr;  // the current kinematic estimate
  const SensorCell* cell = nullptr;    // the current cell estimate
  TargetKind kind = TargetKind::Point;
  std::vector<int> targets;  // the target ids measured at every configuration
  int station = 0;           // the station that measures them
  // The rows measured so far (auto's lack of fit); null or empty before the first batch.
  const MeasurementSet* measured = nullptr;
  // Of a row's position (and of the lack of fit); with a beam model in the station's
  // noise, a point's total σ (the model gives its ellipsoid's shape).
  double position_sigma_mm = 0.1;
  double rotation_sigma_rad = 0.05 * 3.14159265358979323846 / 180;
  // The last fit's position residual scale per axis (CellIdentificationResult's), 0 before
  // one: with a beam model, what it leaves beyond the rows' σ is added on every axis, as
  // identification adds it, so that a model error far above a tracker's few micrometres
  // is not weighed as the beam's shape.
  double unexplained_mm = 0;
  double singular_cutoff = 1e-8;  // of the column-scaled Jacobian of the basis sample
  double still_joint_deg = 0.1;   // a joint whose range in the basis sample is below this
  bool include_fixed_links = true;
};
// Throws ConfigError naming what is missing or inconsistent.
void validate(const MeasurementDesign& d);
// A design for configurations measured as in `log`: every target id it has, the station
// of its first row, and the median σ of its rows where it states them (else the σ given).
// The estimates and the measured rows are the caller's to set.
MeasurementDesign design_like(const MeasurementSet& log, double position_sigma_mm,
                              double rotation_sigma_rad);

class MeasurementFeatures {
 public:
  // Linearizes at d's estimates; the identifiable subspace is that of the stacked
  // Jacobian of `basis_configurations` (dof × m, m ≥ 1).
  MeasurementFeatures(const MeasurementDesign& d, const Eigen::MatrixXd& basis_configurations);
  Eigen::Index rank() const { return B_.cols(); }
  Eigen::Index rows_per_configuration() const { return rows_; }
  // The block of configuration q (rows_per_configuration() × rank()).
  Eigen::MatrixXd block(const double* q) const;
  // The blocks of configurations Q (dof × N); OpenMP over configurations. Whitened by the
  // rows' noise: with a tracker's beam model each point by its ellipsoid (the information
  // a measurement carries), or `by_beam` false: by the design's σ on every axis (errors in
  // millimetres, as bait's target weighs them).
  BlockFeatures features(const Eigen::MatrixXd& Q, int threads = 1, bool by_beam = true) const;
  // Whether the station's rows are whitened by a beam model.
  bool by_beam() const;

 private:
  // Unscaled, unprojected Jacobian of configurations Q: (N · rows) × parameters.
  Eigen::MatrixXd jacobian(const Eigen::MatrixXd& Q, bool by_beam = true) const;
  MeasurementDesign d_;
  std::vector<DhParameter> params_;
  Eigen::VectorXd still_;  // per joint: the value a joint that never moves is held at, or NaN
  Eigen::Index rows_ = 0;
  Eigen::MatrixXd B_;  // parameters × r, the column scaling folded in
};

// auto's lack of fit on measurements: the measured rows' squared residuals against d's
// estimates over σ², position and rotation apart, with `parameters` estimated
// parameters' degrees of freedom taken out (1: at the noise level). NaN when nothing was
// measured or there are no more residuals than parameters.
LackOfFit measurement_lack_of_fit(const MeasurementDesign& d, Eigen::Index parameters);

}  // namespace alcal
