#pragma once
// Identification from measurements in a sensor frame (measurement.hpp) over parameter
// blocks: the arm's kinematic parameters (dh_identification.hpp's {link, kind}) and its
// joint errors (compliance, transmission harmonics; joint_errors.hpp), each
// unknown or prior sensor station (6: a translation and a rotation about the robot's
// base axes, so that a tracker metres away does not dominate) and each target offset (3
// for a point, 6 for a pose). One residual block a row (3 rows a point, 6 a pose),
// whitened by the row's σ and the fit's own residual scale; a prior block adds its
// deviation over its σ. Levenberg–Marquardt with a truncated SVD of the column-scaled
// Jacobian, an M-estimator by reweighting, and the rows beyond K σ dropped and refitted.
//
// The gauge: a sensor frame trades against the arm's first moving joint (its origin and
// zero), a target offset against the last moving joint's motion-side parameters. When
// every station is unknown, the parameters before the first moving joint's motion are
// held at nominal; when every tip target is unknown, those after the last moving joint's
// motion. A joint that never moves in the data keeps its zero at nominal. What is held
// is reported, and what the SVD still cannot separate is named.
#include <Eigen/Core>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "alcal/kinematics/dh_identification.hpp"
#include "alcal/measure/cell.hpp"
#include "alcal/measure/registration.hpp"

namespace alcal {

enum class RobustLoss : std::uint8_t { None, Huber, Cauchy };

struct CellIdentificationOptions {
  bool hold_kinematics = false;     // fit the cell only (the nominal arm's error, "before")
  bool include_fixed_links = true;  // DH chains: identify fixed links too (held if gauge)
  // Compliance and transmission terms identified beside the geometry (joint_errors.hpp;
  // gravity: the chain's, in the base frame). A chain that has joint errors identifies its
  // own terms, from their values.
  JointErrorShape joint_errors{};
  // A prior on each joint error term's change from its start (zero for terms asked for by
  // joint_errors): σ the value that deflects its joint by this many degrees (rms over the
  // measured configurations). On a real arm the terms' many
  // nearly collinear combinations otherwise fit the noise with values far beyond any
  // deflection; 0: no prior.
  double joint_error_prior_deg = 0.1;
  RobustLoss loss = RobustLoss::Huber;
  double reject_sigma = 4;  // drop rows beyond this many σ after the fit; 0 keeps all
  int max_iterations = 100;
  double singular_cutoff = 1e-8;  // of the column-scaled Jacobian, relative to σ_max
  double still_joint_deg = 0.1;   // a joint whose range in the data is below this never moved
  // Names of the chain's links in reports (e.g. the URDF joints); empty: "link i".
  std::vector<std::string> link_names;
  // Noise-free or held-out rows of the same cell whose RMS target distance the fit's
  // covariance predicts (CellIdentificationResult::predicted_rms_mm); null: none.
  const MeasurementSet* predict_on = nullptr;
  void validate() const;
};

// Why a parameter was not estimated, or that it was.
enum class ParameterRole : std::uint8_t {
  Estimated,
  HeldGauge,
  HeldStillJoint,
  HeldKinematics,
  HeldDuplicate,
  HeldNoLoad  // a joint error term whose regressor vanishes on the measured configurations
};

struct ParameterReport {
  ParameterReport(std::string name_, std::string block_,
                  ParameterRole role_ = ParameterRole::Estimated)
      : name(std::move(name_)), block(std::move(block_)), role(role_) {}
  std::string name;   // "L.a", "U.origin.tx", "sensor0.rz", "target1.y"
  std::string block;  // "kinematic", "sensor", "target"
  ParameterRole role = ParameterRole::Estimated;
  bool identifiable = true;  // alone (not part of a truncated direction)
  double change = 0;         // from the start (mm or rad; kinematic: from nominal)
  double std = 0;            // standard deviation, when identifiable
};

struct Observability {
  int rank = 0, parameters = 0, rows = 0, measurements = 0;
  Eigen::VectorXd singular_values;  // of the scaled, whitened Jacobian, descending
  double condition = 0;             // σ_max / σ_min over the kept directions
  double o1 = 0;                    // Borm & Menq: (σ_1⋯σ_m)^(1/m) / √n
  // Each truncated direction: its parameters with |weight| ≥ 0.1, largest first.
  std::vector<std::vector<std::pair<std::string, double>>> unidentifiable;
};

struct RejectedRow {
  Eigen::Index row = 0;
  double residual_mm = 0, residual_deg = 0;
  double sigmas = 0;  // the residual in units of the row's σ
};

struct CellIdentificationResult {
  explicit CellIdentificationResult(SerialChain identified) : chain(std::move(identified)) {}
  SerialChain chain;
  SensorCell cell;
  std::vector<ParameterReport> parameters;
  Observability observability;
  std::vector<RejectedRow> rejected;
  std::vector<int> still_joints;  // active joint indices that never moved
  Registration registration;
  int iterations = 0;
  double residual_scale_mm = 0;    // the fit's robust position residual scale (per axis)
  double rms_mm = 0, rms_deg = 0;  // of the kept rows after the fit
  // The linearized prediction on options.predict_on: sqrt(mean over its rows of
  // tr(J_r C J_rᵀ)), C the estimated parameters' covariance, J_r a row's Jacobian (the
  // parameters' share of the error only, not the rows' own noise). NaN without predict_on.
  double predicted_rms_mm = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::string> warnings;
};

// Identifies `nominal` and `cell`'s unknown and prior blocks from `m`; blocks the cell
// lacks are unknown (complete_cell). Throws ConfigError for a set whose joint count is not
// the chain's, an empty set, or a registration that cannot start.
CellIdentificationResult identify_with_cell(const SerialChain& nominal, const MeasurementSet& m,
                                            const SensorCell& cell,
                                            const CellIdentificationOptions& options = {});

// The linearization identification uses (for tests and tools): unweighted residuals of
// every row (predicted − measured in the base frame; 3 rows a point [mm], 6 a pose [mm,
// rad]) and their Jacobian with respect to `params`, then each station's translation and
// rotation about the base axes, then each target's offset, in cell order, every block
// free. `step` of that layout moves the chain and the cell as identification does.
struct MeasurementLinearization {
  Eigen::VectorXd residual;
  Eigen::MatrixXd jacobian;
};
MeasurementLinearization linearize_measurements(const SerialChain& chain, const MeasurementSet& m,
                                                const SensorCell& cell,
                                                const std::vector<DhParameter>& params);
std::pair<SerialChain, SensorCell> step_measurement_model(const SerialChain& chain,
                                                          const SensorCell& cell,
                                                          const std::vector<DhParameter>& params,
                                                          const Eigen::VectorXd& step);

}  // namespace alcal
