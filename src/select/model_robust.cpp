#include "alcal/select/model_robust.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "alcal/core/error.hpp"
#include "alcal/core/rng.hpp"
#include "alcal/kinematics/pose.hpp"

namespace alcal {

std::string to_string(DesignRegime r) {
  switch (r) {
    case DesignRegime::Prior:
      return "prior";
    case DesignRegime::Parametric:
      return "parametric";
    case DesignRegime::Robust:
      return "robust";
  }
  return "?";
}

LackOfFit lack_of_fit(const DhChain& kinematics, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& Y,
                      double position_sigma_mm, double rotation_sigma_rad, Eigen::Index parameters,
                      int threads) {
  LackOfFit out;
  if (Q.cols() == 0) return out;
  if (Y.rows() != 7 || Y.cols() != Q.cols())
    throw ConfigError("lack of fit: the measured poses are " + std::to_string(Y.rows()) + " x " +
                      std::to_string(Y.cols()) + ", expected 7 x " + std::to_string(Q.cols()) +
                      " (one pose per measured configuration)");
  // Each group (3 position, 3 rotation rows a pose) carries half of the parameters.
  const double dof = 3.0 * double(Q.cols()) - 0.5 * double(parameters);
  out.degrees_of_freedom = dof;
  if (!(dof > 0)) return out;
  const Eigen::MatrixXd P = kinematics.forward_batch(Q, threads);
  double position = 0, rotation = 0;
  for (Eigen::Index i = 0; i < Q.cols(); ++i) {
    position += (Y.col(i).head<3>() - P.col(i).head<3>()).squaredNorm();
    const Eigen::Matrix3d R = rotation_from_quaternion(Y.col(i).tail<4>()) *
                              rotation_from_quaternion(P.col(i).tail<4>()).transpose();
    const double angle = Eigen::AngleAxisd(R).angle();
    rotation += angle * angle;
    if (!std::isfinite(position) || !std::isfinite(rotation))
      throw ConfigError("lack of fit: measured pose " + std::to_string(i) +
                        " (or its configuration) is not finite");
  }
  out.position = position / (position_sigma_mm * position_sigma_mm) / dof;
  out.rotation = rotation / (rotation_sigma_rad * rotation_sigma_rad) / dof;
  return out;
}

RobustDesignPlan plan_robust_design(const LackOfFit& fit) {
  RobustDesignPlan plan;
  plan.fit = fit;
  if (std::isnan(fit.position) || std::isnan(fit.rotation)) return plan;
  // s² of pure noise is χ²/dof: mean 1, standard error sqrt(2/dof).
  const double limit = 1 + 3 * std::sqrt(2 / fit.degrees_of_freedom);
  plan.regime = fit.position <= limit && fit.rotation <= limit ? DesignRegime::Parametric
                                                               : DesignRegime::Robust;
  return plan;
}

KernelFeatures::KernelFeatures(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                               Eigen::Index count, double lengthscale)
    : lower_(lower) {
  if (lower.size() != upper.size() || lower.size() == 0)
    throw ConfigError("kernel features: joint limits of different sizes");
  if (count < 1 || !(lengthscale > 0))
    throw ConfigError("kernel features: need count >= 1 and a lengthscale > 0");
  // A joint that does not move (a range of 0) plays no part in the kernel.
  inv_range_ = (upper - lower).unaryExpr([](double r) { return r > 1e-12 ? 1 / r : 0.0; });
  Rng rng(0x68657264ULL);  // a fixed stream: the same kernel for every call
  omega_.resize(count, lower.size());
  for (Eigen::Index r = 0; r < count; ++r)
    for (Eigen::Index j = 0; j < lower.size(); ++j) omega_(r, j) = rng.normal() / lengthscale;
  b_.resize(count);
  for (Eigen::Index r = 0; r < count; ++r) b_[r] = rng.uniform(0, 6.283185307179586);
}

Eigen::VectorXd KernelFeatures::at(const double* q) const {
  const Eigen::VectorXd u =
      (Eigen::Map<const Eigen::VectorXd>(q, lower_.size()) - lower_).cwiseProduct(inv_range_);
  const Eigen::VectorXd c = (omega_ * u + b_).array().cos().matrix();
  return c / std::max(c.norm(), 1e-300);
}

Eigen::MatrixXd KernelFeatures::of(const Eigen::MatrixXd& Q) const {
  Eigen::MatrixXd Psi(count(), Q.cols());
  for (Eigen::Index i = 0; i < Q.cols(); ++i) Psi.col(i) = at(Q.col(i).data());
  return Psi;
}

KernelHerding::KernelHerding(const Eigen::MatrixXd& target, const Eigen::MatrixXd& measured) {
  if (target.cols() == 0) throw ConfigError("kernel herding: no target configurations");
  if (measured.cols() && measured.rows() != target.rows())
    throw ConfigError("kernel herding: " + std::to_string(measured.rows()) +
                      " features of the measured configurations, " + std::to_string(target.rows()) +
                      " of the target's");
  mean_ = target.rowwise().mean();
  // Nothing measured yet: a zero sum (Eigen's row sums of no columns read a null pointer).
  sum_ = measured.cols() ? Eigen::VectorXd(measured.rowwise().sum())
                         : Eigen::VectorXd::Zero(target.rows());
  n_ = double(measured.cols());
}

double KernelHerding::score(const Eigen::VectorXd& psi) const {
  return psi.dot(mean_) - psi.dot(sum_) / (n_ + 1);
}

Eigen::VectorXd KernelHerding::scores(const Eigen::MatrixXd& Psi) const {
  return Psi.transpose() * (mean_ - sum_ / (n_ + 1));
}

void KernelHerding::add(const Eigen::VectorXd& psi) {
  sum_ += psi;
  n_ += 1;
}

}  // namespace alcal
