#pragma once
// A serial chain of links after an optional fixed base transform. A link has one of
// two shapes:
//   dh     — a standard Denavit–Hartenberg link (thesis Eq. 4.2):
//            T_i = Rz(offset + q_i) · Tz(d) · Tx(a) · Rx(alpha);
//   origin — a joint as URDF writes it: a fixed origin, then the motion,
//            T_i = origin · M(offset + q_i), M a rotation about (revolute) or a
//            translation along (prismatic) the unit `axis` of the origin's frame.
// DH is one way to build a chain (the TOML robot files); URDF files build origin
// links, their fixed joints folded into the next origin (a chain of fixed joints after
// the last moving one becomes a fixed origin link, the tool frame). Links are either
// active joints with limits or fixed at a value (the iCub torso at 0°). The chain is
// immutable; the scratch space lives in an `FkWorkspace` sized once (Pinocchio's
// Model/Data split).
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "alcal/kinematics/pose.hpp"

namespace alcal {

enum class LinkShape : std::uint8_t { Dh, Origin };

struct ChainLink {
  double a = 0;       // dh: [mm]
  double d = 0;       // dh: [mm]
  double alpha = 0;   // dh: [rad]
  double offset = 0;  // joint offset added to q [rad, mm for a prismatic joint]
  bool fixed = false;
  double fixed_value = 0;   // joint value of a fixed link
  double min = 0, max = 0;  // limits of an active joint [rad, mm for a prismatic joint]
  LinkShape shape = LinkShape::Dh;
  Pose origin;                                      // origin: fixed part [mm]
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // origin: joint axis (normalized by the chain)
  bool prismatic = false;                           // origin: translation along the axis
  // The load the link carries (URDF <inertial>, a TOML link's mass_kg and com_mm): its
  // mass and first mass moment m·c [kg mm] in the frame after the link, what
  // `--compliance joints` turns into gravity torques. Zero: no load.
  double mass_kg = 0;
  Eigen::Vector3d moment_kg_mm = Eigen::Vector3d::Zero();
};

// An active origin link (revolute unless `prismatic`), and a fixed one (a tool frame or
// folded fixed joints).
ChainLink joint_link(const Pose& origin, const Eigen::Vector3d& axis, double min, double max,
                     bool prismatic = false);
ChainLink fixed_link(const Pose& origin);

class SerialChain;
struct JointErrors;  // joint_errors.hpp

// Scratch space of one FK evaluation: frames[0] is the base, frames[i+1] the frame
// after link i (so frames.back() is the end effector). For an origin link that is the
// child link's frame of its URDF joint.
struct FkWorkspace {
  explicit FkWorkspace(const SerialChain& chain);
  std::vector<Pose> frames;
};

class SerialChain {
 public:
  // Throws ConfigError for an empty chain, no active joint, min > max, a non-finite
  // parameter, a zero axis or an origin rotation that is not orthonormal.
  SerialChain(std::vector<ChainLink> links, Pose base = {}, std::string name = "robot");

  const std::string& name() const { return name_; }
  const std::vector<ChainLink>& links() const { return links_; }
  const Pose& base() const { return base_; }
  int num_links() const { return static_cast<int>(links_.size()); }
  // True when every link is a DH link (a chain a TOML robot file can hold).
  bool all_dh() const { return all_dh_; }
  // Number of active joints.
  int dof() const { return static_cast<int>(active_.size()); }
  // Index in links() of active joint j.
  int active_link(int j) const { return active_[j]; }
  // Joint limits of the active joints [rad], size dof().
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }

  // True when a link carries a load (mass_kg > 0).
  bool has_loads() const;

  // Gravity [m/s^2] in the frame the poses are in, after base() (the robot file's
  // `gravity`; default 0, 0, -9.81): what the joints' compliance carries.
  const Eigen::Vector3d& gravity() const { return gravity_; }
  SerialChain with_gravity(const Eigen::Vector3d& g) const;  // throws ConfigError if not finite
  // Joint errors (joint_errors.hpp): the joints reach q + δq(q) when commanded q, and
  // forward and forward_frames apply them. None by default.
  const JointErrors* joint_errors() const { return joint_errors_.get(); }
  // This chain with `errors` (their terms those of joint_error_terms for this chain, one
  // finite value each; else ConfigError), or without any (nullptr).
  SerialChain with_joint_errors(std::shared_ptr<const JointErrors> errors) const;
  // The angles the joints reach when commanded q: q + δq(q), or q without joint errors.
  Eigen::VectorXd joint_angles(const double* q) const;

  // End-effector pose for active joint values q [rad], size dof(). Allocation-free
  // without joint errors.
  Pose forward(const double* q) const;
  // Every intermediate frame into ws.frames (for Jacobians and identification), at the
  // angles the joints reach.
  void forward_frames(const double* q, FkWorkspace& ws) const;
  // The same at exactly q, whatever the joint errors (their regressors read these).
  void geometric_frames(const double* q, FkWorkspace& ws) const;
  // Poses (7 × N: x,y,z [mm], qw,qx,qy,qz) of configurations Q (dof × N, [rad]).
  // OpenMP over configurations with `threads` threads; each column is independent,
  // so the result does not depend on the thread count.
  Eigen::MatrixXd forward_batch(const Eigen::MatrixXd& Q, int threads = 1) const;

  // The axis (unit, world frame) of link i's joint and a point on it, from frames that
  // forward_frames filled: z of frames[i] at its origin for a DH link, the origin link's
  // axis in frames[i+1] at that frame's origin.
  void joint_axis(int i, const FkWorkspace& ws, Eigen::Vector3d& axis,
                  Eigen::Vector3d& point) const;

  // The index of the first active joint outside its limits, or -1.
  int first_outside_limits(const double* q, double tolerance = 0) const;

 private:
  // An origin link, precomputed: T·fixed_part, then Rz(v) or Tz(v), then T·axis_back
  // when the axis is not z (fixed_part = origin·S with S z = axis, axis_back = Sᵀ, so
  // origin·M_axis(v) = origin·S·M_z(v)·Sᵀ). For a fixed link fixed_part is all of it.
  struct OriginStep {
    Pose fixed_part;
    Eigen::Matrix3d axis_back = Eigen::Matrix3d::Identity();
    bool has_axis_back = false;
  };
  void apply(int i, const double* q, int& j, Pose& T) const;

  std::vector<ChainLink> links_;
  Pose base_;
  std::string name_;
  bool all_dh_ = true;
  std::vector<int> active_;
  Eigen::VectorXd lower_, upper_;
  std::vector<double> cos_alpha_, sin_alpha_, cos_fixed_, sin_fixed_;
  std::vector<OriginStep> steps_;
  Eigen::Vector3d gravity_{0, 0, -9.81};
  std::shared_ptr<const JointErrors> joint_errors_;
};

// The same kinematics with every DH link written as origin links: each joint's origin
// is the previous link's Tz(d)·Tx(a)·Rx(alpha) (fixed DH links folded in), the axis z,
// the offset kept, and the last link's tail a fixed tool link. FK equal up to rounding.
// Gravity is kept; a chain with joint errors or link loads is refused (ConfigError): their
// compliance terms and loads belong to the links they were identified on.
SerialChain origin_form(const SerialChain& chain);

}  // namespace alcal
