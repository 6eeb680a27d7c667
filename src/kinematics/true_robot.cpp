#include "alcal/kinematics/true_robot.hpp"

#include <cmath>
#include <string>

#include "alcal/core/error.hpp"
#include "alcal/core/units.hpp"

namespace alcal {
namespace {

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
    if (l.shape == LinkShape::Origin) {
      Pose d;
      d.t = {s.a_mm * rng.normal(), s.a_mm * rng.normal(), s.d_mm * rng.normal()};
      Eigen::Vector3d r;
      for (int k = 0; k < 3; ++k) r[k] = s.alpha_deg * kDeg * rng.normal();
      if (r.norm() > 0) d.R = Eigen::AngleAxisd(r.norm(), r / r.norm()).toRotationMatrix();
      l.origin = l.origin.compose(d);
      if (!l.fixed) l.offset += (l.prismatic ? s.d_mm : s.offset_deg * kDeg) * rng.normal();
      continue;
    }
    l.a += s.a_mm * rng.normal();
    l.d += s.d_mm * rng.normal();
    l.alpha += s.alpha_deg * kDeg * rng.normal();
    l.offset += s.offset_deg * kDeg * rng.normal();
  }
  return DhChain(std::move(links), nominal.base(), nominal.name()).with_gravity(nominal.gravity());
}

namespace {
// Position noise, then a random small rotation R·exp([ω]×) with ω ~ N(0, σ²I).
Vector7d with_noise(Pose T, const MeasurementNoise& noise, Rng& rng) {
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
}  // namespace

Vector7d measure(const DhChain& robot, const double* q, const MeasurementNoise& noise, Rng& rng) {
  return with_noise(robot.forward(q), noise, rng);
}

Vector7d measure(const TrueRobot& robot, const double* q, ArmState& state,
                 const MeasurementNoise& noise, Rng& rng) {
  return with_noise(robot.move_to(q, state), noise, rng);
}

void validate(const NonGeometricErrors& e, int num_links) {
  // Bounds far beyond any arm, so that a typo cannot make the joint angles overflow.
  auto bounded = [](double v, const char* what, double max) {
    check_sigma(v, what);
    if (v > max)
      throw ConfigError(std::string(what) + " = " + std::to_string(v) +
                        "; must be <= " + std::to_string(max));
  };
  bounded(e.compliance_deg_per_nm, "compliance_deg_per_nm", 10);
  bounded(e.link_mass_kg_each, "link_mass_kg", 1000);
  bounded(e.encoder_deg, "encoder_deg", 10);
  bounded(e.backlash_deg, "backlash_deg", 10);
  if (e.gravity.allFinite() && e.gravity.norm() > 1000)
    throw ConfigError("gravity: |g| must be <= 1000 m/s^2");
  if (!e.link_mass_kg.empty() && int(e.link_mass_kg.size()) != num_links)
    throw ConfigError("link_mass_kg has " + std::to_string(e.link_mass_kg.size()) +
                      " values; the robot has " + std::to_string(num_links) + " links");
  for (double m : e.link_mass_kg) bounded(m, "link_mass_kg", 1000);
  if (!e.gravity.allFinite()) throw ConfigError("gravity must be finite");
  if (e.encoder_harmonics < 1 || e.encoder_harmonics > 16)
    throw ConfigError("encoder_harmonics = " + std::to_string(e.encoder_harmonics) +
                      "; must be in [1, 16]");
}

TrueRobot::TrueRobot(DhChain chain) : TrueRobot(std::move(chain), {}, Rng(0)) {}

TrueRobot::TrueRobot(DhChain chain, NonGeometricErrors errors, Rng rng)
    : chain_(std::move(chain)), errors_(std::move(errors)) {
  validate(errors_, chain_.num_links());
  const int n = chain_.dof(), H = errors_.encoder_harmonics;
  amplitude_ = Eigen::MatrixXd::Zero(n, H);
  phase_ = Eigen::MatrixXd::Zero(n, H);
  backlash_ = Eigen::VectorXd::Zero(n);
  if (errors_.encoder_deg > 0)
    for (int j = 0; j < n; ++j)
      for (int h = 0; h < H; ++h) {
        amplitude_(j, h) = errors_.encoder_deg * kDeg * rng.normal() / (h + 1);
        phase_(j, h) = rng.uniform(0, 2 * 3.14159265358979323846);
      }
  if (errors_.backlash_deg > 0)
    for (int j = 0; j < n; ++j) backlash_[j] = errors_.backlash_deg * kDeg * rng.uniform(0.5, 1.5);
  mass_ = errors_.link_mass_kg.empty()
              ? std::vector<double>(std::size_t(chain_.num_links()), errors_.link_mass_kg_each)
              : errors_.link_mass_kg;
}

ArmState TrueRobot::start_state() const {
  return {(chain_.lower() + chain_.upper()) / 2,
          std::vector<signed char>(std::size_t(chain_.dof()), 1)};
}

Eigen::VectorXd TrueRobot::load_torques(const double* q) const {
  FkWorkspace ws(chain_);
  chain_.forward_frames(q, ws);
  const int n = chain_.dof(), L = chain_.num_links();
  Eigen::VectorXd tau(n);
  for (int j = 0; j < n; ++j) {
    const int i = chain_.active_link(j);
    Eigen::Vector3d z, o;
    chain_.joint_axis(i, ws, z, o);
    Eigen::Vector3d moment = Eigen::Vector3d::Zero();
    for (int k = i; k < L; ++k)
      moment += ((ws.frames[std::size_t(k) + 1].t - o) * 1e-3)
                    .cross(mass_[std::size_t(k)] * errors_.gravity);
    tau[j] = z.dot(moment);
  }
  return tau;
}

Eigen::VectorXd TrueRobot::actual_angles(const double* q, const ArmState& state) const {
  const int n = chain_.dof();
  Eigen::VectorXd a(n);
  for (int j = 0; j < n; ++j) {
    double e = 0;
    for (Eigen::Index h = 0; h < amplitude_.cols(); ++h)
      e += amplitude_(j, h) * std::sin(double(h + 1) * q[j] + phase_(j, h));
    a[j] = q[j] + e + 0.5 * backlash_[j] * state.direction[std::size_t(j)];
  }
  if (errors_.compliance_deg_per_nm > 0)
    a += errors_.compliance_deg_per_nm * kDeg * load_torques(a.data());
  return a;
}

Pose TrueRobot::move_to(const double* q, ArmState& state) const {
  for (int j = 0; j < chain_.dof(); ++j) {
    if (q[j] > state.last[j]) state.direction[std::size_t(j)] = 1;
    if (q[j] < state.last[j]) state.direction[std::size_t(j)] = -1;
    state.last[j] = q[j];
  }
  if (!errors_.any()) return chain_.forward(q);
  const Eigen::VectorXd a = actual_angles(q, state);
  return chain_.forward(a.data());
}

Eigen::MatrixXd measure_batch(const TrueRobot& robot, const Eigen::MatrixXd& Q,
                              const MeasurementNoise& noise, Rng& rng) {
  validate(noise);
  ArmState state = robot.start_state();
  Eigen::MatrixXd Y(7, Q.cols());
  for (Eigen::Index c = 0; c < Q.cols(); ++c)
    Y.col(c) = measure(robot, Q.col(c).data(), state, noise, rng);
  return Y;
}

Eigen::MatrixXd TrueRobot::poses(const Eigen::MatrixXd& Q, int threads) const {
  if (!errors_.any()) return chain_.forward_batch(Q, threads);
  Rng unused(0);  // no noise: no draws
  return measure_batch(*this, Q, {}, unused);
}

TrueRobot make_true_robot(const DhChain& nominal, const PerturbationSigmas& sigmas,
                          const NonGeometricErrors& errors, std::uint64_t seed) {
  Rng rng(seed);
  DhChain chain = perturb(nominal, sigmas, rng);
  return TrueRobot(std::move(chain), errors, rng.fork(1));
}

}  // namespace alcal
