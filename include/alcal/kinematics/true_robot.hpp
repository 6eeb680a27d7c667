#pragma once
// The "true robot" of a simulated calibration: the nominal DH model with seeded
// Gaussian perturbations of its parameters, non-geometric errors no DH table can
// express, and measurement noise when labeling. All magnitudes default to zero, the
// thesis's setting (labels from the nominal model).
//
// Non-geometric errors (docs/model-kinds.md). Commanded angles q
// (what the encoders report) become the angles the joints really have:
//   q1_j = q_j + e_j(q_j) + b_j·s_j/2
//   e_j(q) = sum_h A_jh · sin(h·q + phi_jh)           encoder error, h = 1..H
//   s_j    = sign of the last nonzero move of joint j  backlash (+1 at start)
//   q*_j   = q1_j + c · tau_j(q1)                     joint compliance
//   tau_j  = z_j · sum_{k >= link(j)} (p_k - o_j) x (m_k g)
// tau_j is the gravity load torque [N m] on joint j from point masses m_k at the end
// of every downstream link k (positions p_k, joint axis z_j at origin o_j, all from the
// true chain at q1; first order: the deflection does not move the loads). The pose is
// the true chain's FK at q*. Draws: A_jh = encoder_deg · N(0,1) / h, phi_jh ~ U(0, 2 pi),
// b_j = backlash_deg · U(0.5, 1.5).
#include <Eigen/Core>
#include <vector>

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
// alpha, offset. An origin link (URDF) instead gets origin ← origin·(Exp(r), t) with
// t_x, t_y ~ a_mm, t_z ~ d_mm, each r_k ~ alpha_deg, then (active links) its joint
// offset ~ offset_deg (a prismatic joint's ~ d_mm), drawn in that order.
DhChain perturb(const DhChain& nominal, const PerturbationSigmas& sigmas, Rng& rng);

struct MeasurementNoise {
  double position_mm = 0;   // per-axis standard deviation [mm]
  double rotation_deg = 0;  // per-axis standard deviation of a small rotation vector [deg]
};
void validate(const MeasurementNoise& n);

struct NonGeometricErrors {
  double compliance_deg_per_nm = 0;  // c: joint deflection per N m of load torque [deg / (N m)]
  std::vector<double> link_mass_kg;  // m_k per link; empty: link_mass_kg_each for every link
  double link_mass_kg_each = 0.3;
  Eigen::Vector3d gravity{0, 0, -9.81};  // g [m/s^2] in the chain's world frame
  double encoder_deg = 0;                // scale of the harmonic amplitudes [deg]
  int encoder_harmonics = 3;             // H
  double backlash_deg = 0;               // mean dead-band width per joint [deg]
  bool any() const { return compliance_deg_per_nm > 0 || encoder_deg > 0 || backlash_deg > 0; }
};
void validate(const NonGeometricErrors& e, int num_links);  // throws ConfigError naming the field

// Where the arm comes from, for backlash: the last commanded configuration and the
// direction (+1 / -1) of the last nonzero move of every joint.
struct ArmState {
  Eigen::VectorXd last;
  std::vector<signed char> direction;
};

// The robot that is measured: a DH chain plus drawn non-geometric errors. Immutable;
// the motion history lives in an ArmState.
class TrueRobot {
 public:
  TrueRobot(DhChain chain);  // geometric errors only (implicit: a DH chain is such a robot)
  // Draws the encoder harmonics and backlash widths from `rng` (in that order).
  TrueRobot(DhChain chain, NonGeometricErrors errors, Rng rng);

  const DhChain& chain() const { return chain_; }
  const NonGeometricErrors& errors() const { return errors_; }
  // The arm at rest at the middle of its joint ranges, every joint last moved upwards.
  ArmState start_state() const;
  // The angles the joints really reach when commanded q (size dof) from `state`.
  Eigen::VectorXd actual_angles(const double* q, const ArmState& state) const;
  // The gravity load torque on every active joint at joint angles q [N m].
  Eigen::VectorXd load_torques(const double* q) const;
  // Moves to q (updating `state`) and returns the true pose there.
  Pose move_to(const double* q, ArmState& state) const;
  // Noise-free poses (7 × N) of the columns of Q visited in column order from the
  // start state: the evaluation truth. Geometric-only robots use `threads`.
  Eigen::MatrixXd poses(const Eigen::MatrixXd& Q, int threads = 1) const;

 private:
  DhChain chain_;
  NonGeometricErrors errors_;
  Eigen::MatrixXd amplitude_, phase_;  // dof × H [rad]
  Eigen::VectorXd backlash_;           // dof [rad]
  std::vector<double> mass_;           // per link [kg]
};

// The true robot of a scenario: `nominal` perturbed by `sigmas`, then non-geometric
// errors drawn, all from one seed.
TrueRobot make_true_robot(const DhChain& nominal, const PerturbationSigmas& sigmas,
                          const NonGeometricErrors& errors, std::uint64_t seed);

// The measured pose (x,y,z,qw,qx,qy,qz) of configuration q [rad]: FK of `robot`,
// then position noise and a random small rotation R·exp([ω]×) with ω ~ N(0, σ²I).
Vector7d measure(const DhChain& robot, const double* q, const MeasurementNoise& noise, Rng& rng);

// Labels every column of Q (dof × N) with `measure`, visited in column order from the
// start state; 7 × N.
Eigen::MatrixXd measure_batch(const TrueRobot& robot, const Eigen::MatrixXd& Q,
                              const MeasurementNoise& noise, Rng& rng);

// The same for a true robot moved to q from `state`; adds measurement noise to the pose.
Vector7d measure(const TrueRobot& robot, const double* q, ArmState& state,
                 const MeasurementNoise& noise, Rng& rng);

}  // namespace alcal
