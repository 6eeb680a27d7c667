#pragma once
// A serial chain of standard Denavit–Hartenberg links (thesis Eq. 4.2):
//   T_i = Rz(theta_i + q_i) · Tz(d_i) · Tx(a_i) · Rx(alpha_i),
// after an optional fixed base transform. Links are either active joints with
// limits or fixed at a value (the iCub torso at 0°). The chain is immutable; the
// scratch space lives in an `FkWorkspace` sized once (Pinocchio's Model/Data split).
#include <string>
#include <vector>

#include <Eigen/Core>

#include "alcal/kinematics/pose.hpp"

namespace alcal {

struct DhLink {
  double a = 0;       // [mm]
  double d = 0;       // [mm]
  double alpha = 0;   // [rad]
  double offset = 0;  // theta offset [rad]
  bool fixed = false;
  double fixed_value = 0;     // joint value of a fixed link [rad]
  double min = 0, max = 0;    // limits of an active joint [rad]
};

class DhChain;

// Scratch space of one FK evaluation: frames[0] is the base, frames[i+1] the frame
// after link i (so frames.back() is the end effector).
struct FkWorkspace {
  explicit FkWorkspace(const DhChain& chain);
  std::vector<Pose> frames;
};

class DhChain {
 public:
  // Throws ConfigError for an empty chain, no active joint, or min > max.
  DhChain(std::vector<DhLink> links, Pose base = {}, std::string name = "robot");

  const std::string& name() const { return name_; }
  const std::vector<DhLink>& links() const { return links_; }
  const Pose& base() const { return base_; }
  int num_links() const { return static_cast<int>(links_.size()); }
  // Number of active joints.
  int dof() const { return static_cast<int>(active_.size()); }
  // Index in links() of active joint j.
  int active_link(int j) const { return active_[j]; }
  // Joint limits of the active joints [rad], size dof().
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }

  // End-effector pose for active joint angles q [rad], size dof(). Allocation-free.
  Pose forward(const double* q) const;
  // Every intermediate frame into ws.frames (for Jacobians and identification).
  void forward_frames(const double* q, FkWorkspace& ws) const;
  // Poses (7 × N: x,y,z [mm], qw,qx,qy,qz) of configurations Q (dof × N, [rad]).
  // OpenMP over configurations with `threads` threads; each column is independent,
  // so the result does not depend on the thread count.
  Eigen::MatrixXd forward_batch(const Eigen::MatrixXd& Q, int threads = 1) const;

  // The index of the first active joint outside its limits, or -1.
  int first_outside_limits(const double* q, double tolerance = 0) const;

 private:
  std::vector<DhLink> links_;
  Pose base_;
  std::string name_;
  std::vector<int> active_;
  Eigen::VectorXd lower_, upper_;
  std::vector<double> cos_alpha_, sin_alpha_, cos_fixed_, sin_fixed_;
};

}  // namespace alcal
