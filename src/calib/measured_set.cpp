#include "alcal/calib/measured_set.hpp"

namespace alcal {

MeasuredSet::MeasuredSet(Eigen::Index dof, const StoppingRules& rules)
    : rules_(rules), train_q_(dof, 0), train_y_(7, 0), held_out_q_(dof, 0), held_out_y_(7, 0) {}

void MeasuredSet::add(const Eigen::MatrixXd& Q, const Eigen::MatrixXd& Y) {
  auto append = [](Eigen::MatrixXd& M, const auto& column) {
    M.conservativeResize(Eigen::NoChange, M.cols() + 1);
    M.col(M.cols() - 1) = column;
  };
  for (Eigen::Index j = 0; j < Q.cols(); ++j) {
    const bool held_out = rules_.needs_validation() && (count_ + 1) % rules_.validation_every == 0;
    append(held_out ? held_out_q_ : train_q_, Q.col(j));
    append(held_out ? held_out_y_ : train_y_, Y.col(j));
    ++count_;
  }
}

Eigen::VectorXd MeasuredSet::last() const {
  return train_q_.cols() ? Eigen::VectorXd(train_q_.col(train_q_.cols() - 1)) : Eigen::VectorXd();
}

}  // namespace alcal
