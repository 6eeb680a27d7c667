#pragma once
// orocos-kdl's forward kinematics of a DhChain, the chain built independently from KDL's
// DH segments: the reference of the FK tests and of the poses stored in
// data/reference/icub_fk_kdl.csv (which builds without KDL compare against).
#include <Eigen/Core>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>

#include "alcal/kinematics/dh_chain.hpp"

namespace alcal::test {

inline KDL::Chain kdl_chain(const DhChain& c) {
  KDL::Chain k;
  const Pose& B = c.base();
  k.addSegment(
      KDL::Segment(KDL::Joint(KDL::Joint::None),
                   KDL::Frame(KDL::Rotation(B.R(0, 0), B.R(0, 1), B.R(0, 2), B.R(1, 0), B.R(1, 1),
                                            B.R(1, 2), B.R(2, 0), B.R(2, 1), B.R(2, 2)),
                              KDL::Vector(B.t[0], B.t[1], B.t[2]))));
  for (const DhLink& l : c.links()) {
    if (l.fixed)
      k.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None),
                                KDL::Frame::DH(l.a, l.alpha, l.d, l.offset + l.fixed_value)));
    else
      k.addSegment(
          KDL::Segment(KDL::Joint(KDL::Joint::RotZ), KDL::Frame::DH(l.a, l.alpha, l.d, l.offset)));
  }
  return k;
}

// KDL's poses (7 × N: x, y, z [mm], qw, qx, qy, qz with qw >= 0) of configurations Q
// (dof × N [rad]); false if KDL's solver fails.
inline bool kdl_poses(const DhChain& chain, const Eigen::MatrixXd& Q, Eigen::MatrixXd& Y) {
  const KDL::Chain k = kdl_chain(chain);
  KDL::ChainFkSolverPos_recursive solver(k);
  Y.resize(7, Q.cols());
  for (Eigen::Index c = 0; c < Q.cols(); ++c) {
    KDL::JntArray q(chain.dof());
    for (int j = 0; j < chain.dof(); ++j) q(j) = Q(j, c);
    KDL::Frame f;
    if (solver.JntToCart(q, f) < 0) return false;
    double x, y, z, w;
    f.M.GetQuaternion(x, y, z, w);
    const double sign = w < 0 ? -1 : 1;
    Y.col(c) << f.p.x(), f.p.y(), f.p.z(), sign * w, sign * x, sign * y, sign * z;
  }
  return true;
}

}  // namespace alcal::test
