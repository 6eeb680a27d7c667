#pragma once
// Classical kinematic calibration: identify corrections of the DH parameters (or, for
// chains read from URDF, of every joint origin's 6 parameters and the joint offset) from
// measured poses by Levenberg–Marquardt on position and orientation residuals, with the
// analytic pose Jacobian. Unidentifiable parameter combinations (e.g. a link offset that
// the next joint's offset can absorb) are handled by a truncated SVD; the rank is reported.
#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "alcal/kinematics/dh_chain.hpp"
#include "alcal/kinematics/joint_errors.hpp"

namespace alcal {

// Which parameters are identified: a, d, alpha, offset of every active link (the
// default), optionally of the fixed links too; with `joint_errors`, the terms of a
// compliance and transmission model beside them (joint_errors.hpp; gravity: the chain's).
struct IdentificationOptions {
  bool include_fixed_links = false;
  JointErrorShape joint_errors{};
  double position_weight = 1.0;       // per mm
  double orientation_weight = 100.0;  // per rad (1 mrad weighs like 0.1 mm)
  // A prior at zero on each joint error term but the joints form's compliances (few, and
  // an arm's deflections can be degrees): σ the value that deflects its joint by this
  // many degrees (rms over the measured configurations). With fewer poses than the terms
  // need, their combinations that the poses barely fix otherwise take values that fit
  // the noise and miss everywhere else; 0: no prior.
  double joint_error_prior_deg = 0.1;
  int max_iterations = 50;
  double tolerance = 1e-12;       // stop when the step's norm falls below this
  double singular_cutoff = 1e-9;  // singular values below cutoff·σ_max are dropped
};

struct IdentificationResult {
  DhChain chain;  // the identified robot
  int rank = 0;   // identifiable combinations among the parameters, at the solution (below)
  int parameters = 0;
  int iterations = 0;
  double rms_position_mm = 0;  // residuals after identification
  double rms_orientation_rad = 0;
  // The combinations the poses cannot separate (parameters − rank of them), at the
  // solution: a parameter whose Jacobian column vanishes (below singular_cutoff times the
  // largest column), and the null space of the column-scaled Jacobian of the others (the
  // directions whose singular value is below singular_cutoff·σ_max) in reduced row echelon
  // form, so that rounding does not turn it: each direction as its parameters
  // (parameter_name) with |weight| ≥ 0.1 of a unit vector, largest first. E.g. the compliance of a
  // joint whose axis is parallel to gravity (it carries no torque), or a link's own torque about
  // the first joint beside that joint's first harmonic (both are sin q, cos q).
  std::vector<std::vector<std::pair<std::string, double>>> unidentifiable{};
};

// Indices (link, kind) of the identified parameters. DH links: kind 0..3 = a, d, alpha,
// offset. Origin links (URDF joints): kind 3 = the joint offset (active links only) and
// 4..9 = a small change of the origin in its own frame, origin ← origin·(Exp(r), t):
// 4..6 = t_x, t_y, t_z [mm], 7..9 = r_x, r_y, r_z [rad]. Origin links always identify
// their origin (a tool link too); `include_fixed_links` is about fixed DH links. Kind
// kJointError is the value of the chain's joint error term `term` (link -1); a chain with
// joint errors identifies all of them.
struct DhParameter {
  int link, kind;
  int term = -1;
};
constexpr int kOriginTranslationX = 4, kOriginRotationX = 7, kJointError = 10;
std::vector<DhParameter> identified_parameters(const DhChain& chain,
                                               const IdentificationOptions& o);

// A parameter's name in reports: "link3.a", "link3.origin.tx", or its joint error term's
// (term_name, e.g. "j1 sin q"); links are link<i> unless `link_names[i]` names them.
std::string parameter_name(const DhChain& chain, const DhParameter& p,
                           const std::vector<std::string>& link_names = {});

// The 6 × P Jacobian of the end-effector pose at q (position [mm] rows 0–2, rotation
// [rad] rows 3–5, world frame) with respect to `params` (a, d [mm]; alpha, offset [rad]).
// The columns of joint error terms hold the deflection's regressors fixed (first order).
Eigen::MatrixXd pose_jacobian(const DhChain& chain, const double* q,
                              const std::vector<DhParameter>& params);
// The same for a point rigidly attached to the end frame, at `point` (world frame), from
// frames that forward_frames filled at the commanded angles q (rows 3–5 are the frame's
// rotation as above).
void point_jacobian(const DhChain& chain, const double* q, const FkWorkspace& ws,
                    const Eigen::Vector3d& point, const std::vector<DhParameter>& params,
                    Eigen::Ref<Eigen::MatrixXd> J);

// `nominal` with the parameters moved: DH parameters and joint offsets to nominal +
// total, origin parameters (a local change) composed onto `current`'s origins with `step`
// (total = the sum of the accepted steps + step).
DhChain with_parameter_step(const DhChain& nominal, const DhChain& current,
                            const std::vector<DhParameter>& params, const Eigen::VectorXd& total,
                            const Eigen::VectorXd& step);

// Identifies from measured poses Y (7 × N: x,y,z,qw,qx,qy,qz) at configurations Q
// (dof × N [rad]), starting from `nominal`.
IdentificationResult identify_dh(const DhChain& nominal, const Eigen::MatrixXd& Q,
                                 const Eigen::MatrixXd& Y,
                                 const IdentificationOptions& options = {});

}  // namespace alcal
