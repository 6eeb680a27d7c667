#pragma once
// A simulated sensor: what a cell's first station measures of a true robot's targets,
// with independent noise per target (for trying a tracker log out, and for tests).
#include "alcal/core/rng.hpp"
#include "alcal/kinematics/true_robot.hpp"
#include "alcal/measure/cell.hpp"

namespace alcal {

// What a simulated sensor adds to the true targets. A laser tracker measures a range along
// its beam (interferometer or absolute distance meter) and two angles (encoders): its error
// is an ellipsoid, σ along the beam a constant plus a part that grows with the range, σ
// across it growing with the range. A tracker's maximum permissible error of 15–20 µm +
// 5–6 µm/m is about 2σ. A camera's marker error is the isotropic part.
struct SensorNoise {
  MeasurementNoise isotropic;  // per axis [mm], and the small rotation of pose targets [deg]
  double along_mm = 0;         // σ along the beam at zero range
  double along_mm_per_m = 0;   // and its growth per metre of range
  double across_mm_per_m = 0;  // σ across the beam per metre of range
  double lost_fraction = 0;    // rows lost (a broken beam): left out of the log
  double gross_fraction = 0;   // rows with a gross error of gross_mm in a random direction
  double gross_mm = 0;
  void validate() const;  // throws ConfigError naming the field
};

// Every target of `cell` (one kind) at every column of Q (dof × N [rad], visited in order),
// seen from its first station with `noise`; each row's σ is the isotropic equivalent
// (sqrt of the mean variance over the axes). Throws ConfigError for a cell without a
// station or target, or with targets of both kinds.
MeasurementSet simulate_measurements(const TrueRobot& truth, const Eigen::MatrixXd& Q,
                                     const SensorCell& cell, const SensorNoise& noise, Rng& rng);
// The same with isotropic noise only: N(0, σ²) per axis and a small rotation for pose targets.
MeasurementSet simulate_measurements(const TrueRobot& truth, const Eigen::MatrixXd& Q,
                                     const SensorCell& cell, const MeasurementNoise& noise,
                                     Rng& rng);

}  // namespace alcal
