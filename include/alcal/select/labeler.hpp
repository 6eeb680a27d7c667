#pragma once
// Where labels come from. The engine never assumes a simulator: a labeler is asked
// for the pose of a configuration (and, in pool mode, its index in the pool).
#include <Eigen/Core>

#include "alcal/core/rng.hpp"
#include "alcal/kinematics/dh_chain.hpp"
#include "alcal/kinematics/true_robot.hpp"

namespace alcal {

class Labeler {
 public:
  virtual ~Labeler() = default;
  // The measured pose (x,y,z,qw,qx,qy,qz) of configuration q [rad, size dof]; pool_index
  // is its column in the pool, or -1 for a synthesized configuration.
  virtual Vector7d label(Eigen::Index pool_index, const double* q) = 0;
};

// A simulated robot: the true robot moved to each configuration in the order asked
// (backlash remembers it), plus measurement noise from its own seeded stream (so labels
// do not depend on the selector's draws).
class SimulatedLabeler : public Labeler {
 public:
  SimulatedLabeler(TrueRobot robot, MeasurementNoise noise, std::uint64_t seed)
      : robot_(std::move(robot)), noise_(noise), rng_(seed), state_(robot_.start_state()) {
    validate(noise_);
  }
  Vector7d label(Eigen::Index, const double* q) override {
    return measure(robot_, q, state_, noise_, rng_);
  }
  const TrueRobot& robot() const { return robot_; }

 private:
  TrueRobot robot_;
  MeasurementNoise noise_;
  Rng rng_;
  ArmState state_;
};

// Labels measured ahead of time for every pool configuration (7 × N, same order).
class TableLabeler : public Labeler {
 public:
  explicit TableLabeler(Eigen::MatrixXd poses) : poses_(std::move(poses)) {}
  Vector7d label(Eigen::Index pool_index, const double* q) override;

 private:
  Eigen::MatrixXd poses_;
};

}  // namespace alcal
