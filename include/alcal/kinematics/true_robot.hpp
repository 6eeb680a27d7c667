#pragma once
// The "true robot" of a simulated calibration: the nominal DH model with seeded
// Gaussian perturbations of its parameters, and measurement noise when labeling.
// All magnitudes default to zero, the thesis's setting (labels from the nominal model).
#include <Eigen/Core>

#include "alcal/core/rng.hpp"
#include "alcal/kinematics/dh_chain.hpp"

namespace alcal {

struct PerturbationSigmas {
  double a_mm = 0, d_mm = 0;             // standard deviation of a and d [mm]
  double alpha_deg = 0, offset_deg = 0;  // standard deviation of alpha and theta offset [deg]
};
void validate(const PerturbationSigmas& s);  // throws ConfigError on negative / non-finite

// A copy of `nominal` with every link's a, d, alpha and offset perturbed (fixed
// links too: the torso is part of the real chain). Draw order: link by link, a, d,
// alpha, offset.
DhChain perturb(const DhChain& nominal, const PerturbationSigmas& sigmas, Rng& rng);

struct MeasurementNoise {
  double position_mm = 0;   // per-axis standard deviation [mm]
  double rotation_deg = 0;  // per-axis standard deviation of a small rotation vector [deg]
};
void validate(const MeasurementNoise& n);

// The measured pose (x,y,z,qw,qx,qy,qz) of configuration q [rad]: FK of `robot`,
// then position noise and a random small rotation R·exp([ω]×) with ω ~ N(0, σ²I).
Vector7d measure(const DhChain& robot, const double* q, const MeasurementNoise& noise, Rng& rng);

// Labels every column of Q (dof × N) with `measure`, in column order; 7 × N.
Eigen::MatrixXd measure_batch(const DhChain& robot, const Eigen::MatrixXd& Q,
                              const MeasurementNoise& noise, Rng& rng);

}  // namespace alcal
