#pragma once
// The poses measured so far in a calibration: the training set, and when a validation
// stopping rule is on (stopping.hpp), every validation_every-th measured pose held out.
#include <Eigen/Core>

#include "alcal/calib/stopping.hpp"

namespace alcal {

class MeasuredSet {
 public:
  MeasuredSet(Eigen::Index dof, const StoppingRules& rules);
  // Measured configurations Q (dof × k [rad]) and their poses Y (7 × k), in measuring order.
  void add(const Eigen::MatrixXd& Q, const Eigen::MatrixXd& Y);

  long count() const { return count_; }  // every measured pose, held out or not
  const Eigen::MatrixXd& train_q() const { return train_q_; }
  const Eigen::MatrixXd& train_y() const { return train_y_; }
  const Eigen::MatrixXd& held_out_q() const { return held_out_q_; }
  const Eigen::MatrixXd& held_out_y() const { return held_out_y_; }
  // The last training configuration (where the arm starts the next batch); empty when none.
  Eigen::VectorXd last() const;

 private:
  const StoppingRules& rules_;
  long count_ = 0;
  Eigen::MatrixXd train_q_, train_y_, held_out_q_, held_out_y_;
};

}  // namespace alcal
