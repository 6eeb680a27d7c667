#pragma once
// The continuous branch of a chain's orientation quaternions.
//
// A unit quaternion and its negative are the same rotation, and pose files write the
// one with qw >= 0. As a function of the joint angles that choice jumps wherever the
// hand's rotation crosses qw = 0 (for the iCub arm about one pose in seven is near
// such a jump), and a network trained on it smears the jump. The product of the links'
// half-angle quaternions, q_base · Π q(link i), is continuous over the whole joint box
// (the box is simply connected), so a network learns it far better; predictions are
// turned back to qw >= 0 when they are written (normalize_pose_quaternion).
#include <Eigen/Core>

#include "alcal/kinematics/serial_chain.hpp"

namespace alcal {

// Negates the quaternion (rows 3..6) of each pose in `poses` (7 × N) whose sign differs
// from the chain's continuous branch at configuration Q.col(k) (dof × N [rad]). The
// poses must be of this chain or close to it (a real robot's measured poses and its
// nominal model): the branch is decided by the sign of a dot product that is ±1 for the
// chain's own poses.
void lift_quaternions(const SerialChain& chain, const Eigen::MatrixXd& Q, Eigen::MatrixXd& poses);

// The continuous-branch quaternion (qw, qx, qy, qz) of the hand's rotation at q [rad].
Eigen::Vector4d continuous_quaternion(const SerialChain& chain, const double* q);

}  // namespace alcal
