#include "alcal/kinematics/true_robot.hpp"

#include <cmath>
#include <string>

#include "alcal/core/error.hpp"

namespace alcal {
namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;

void check_sigma(double v, const char* what) {
  if (!(std::isfinite(v) && v >= 0))
    throw ConfigError(std::string(what) + " = " + std::to_string(v) + "; must be finite and >= 0");
}
}  // namespace

void validate(const PerturbationSigmas& s) {
  check_sigma(s.a_mm, "PerturbationSigmas::a_mm");
  check_sigma(s.d_mm, "PerturbationSigmas::d_mm");
  check_sigma(s.alpha_deg, "PerturbationSigmas::alpha_deg");
  check_sigma(s.offset_deg, "PerturbationSigmas::offset_deg");
}

void validate(const MeasurementNoise& n) {
  check_sigma(n.position_mm, "MeasurementNoise::position_mm");
  check_sigma(n.rotation_deg, "MeasurementNoise::rotation_deg");
}

DhChain perturb(const DhChain& nominal, const PerturbationSigmas& s, Rng& rng) {
  validate(s);
  std::vector<DhLink> links = nominal.links();
  for (DhLink& l : links) {
    l.a += s.a_mm * rng.normal();
    l.d += s.d_mm * rng.normal();
    l.alpha += s.alpha_deg * kDeg * rng.normal();
    l.offset += s.offset_deg * kDeg * rng.normal();
  }
  return DhChain(std::move(links), nominal.base(), nominal.name());
}

Vector7d measure(const DhChain& robot, const double* q, const MeasurementNoise& noise, Rng& rng) {
  Pose T = robot.forward(q);
  if (noise.position_mm > 0)
    for (int i = 0; i < 3; ++i) T.t[i] += noise.position_mm * rng.normal();
  if (noise.rotation_deg > 0) {
    Eigen::Vector3d w;
    for (int i = 0; i < 3; ++i) w[i] = noise.rotation_deg * kDeg * rng.normal();
    const double angle = w.norm();
    if (angle > 0) T.R = T.R * Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  }
  return pose_vector(T);
}

Eigen::MatrixXd measure_batch(const DhChain& robot, const Eigen::MatrixXd& Q,
                              const MeasurementNoise& noise, Rng& rng) {
  validate(noise);
  Eigen::MatrixXd Y(7, Q.cols());
  for (Eigen::Index c = 0; c < Q.cols(); ++c) Y.col(c) = measure(robot, Q.col(c).data(), noise, rng);
  return Y;
}

}  // namespace alcal
