#include "alcal/calib/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "alcal/core/error.hpp"

namespace alcal {

PoseErrors pose_errors(const Eigen::MatrixXd& P, const Eigen::MatrixXd& T) {
  if (P.rows() != 7 || T.rows() != 7 || P.cols() != T.cols() || P.cols() == 0)
    throw ConfigError("pose_errors: expected two 7 x N pose sets of equal size, got " +
                      std::to_string(P.rows()) + "x" + std::to_string(P.cols()) + " and " +
                      std::to_string(T.rows()) + "x" + std::to_string(T.cols()));
  PoseErrors e;
  for (Eigen::Index c = 0; c < P.cols(); ++c) {
    e.position_mm += (P.col(c).head<3>() - T.col(c).head<3>()).norm();
    const double dot = std::min(
        1.0, std::abs(P.col(c).tail<4>().normalized().dot(T.col(c).tail<4>().normalized())));
    const double half = std::acos(dot);
    e.angular_rad += half;
    e.geodesic_deg += 2 * half * 180.0 / 3.14159265358979323846;
  }
  const double n = double(P.cols());
  e.position_mm /= n;
  e.angular_rad /= n;
  e.geodesic_deg /= n;
  return e;
}

}  // namespace alcal
