#include "alcal/kinematics/quaternion_lift.hpp"

#include <doctest/doctest.h>

#include <cmath>

#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"

using namespace alcal;

namespace {

// Largest step between consecutive quaternions of the poses along the straight joint
// path from a to b in `steps` steps: the canonical ones (qw >= 0, as FK writes them) and
// the lifted ones.
struct PathSteps {
  double canonical = 0, lifted = 0, joint_rad = 0;
};
PathSteps steps_along(const SerialChain& chain, const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                      int steps) {
  Eigen::MatrixXd Q(a.size(), steps + 1);
  for (int k = 0; k <= steps; ++k) Q.col(k) = a + (b - a) * (double(k) / steps);
  Eigen::MatrixXd P = chain.forward_batch(Q);
  const Eigen::MatrixXd canonical = P;
  lift_quaternions(chain, Q, P);
  PathSteps s;
  s.joint_rad = (b - a).cwiseAbs().sum() / steps;
  for (int k = 0; k < steps; ++k) {
    s.canonical =
        std::max(s.canonical, (canonical.col(k + 1).tail<4>() - canonical.col(k).tail<4>()).norm());
    s.lifted = std::max(s.lifted, (P.col(k + 1).tail<4>() - P.col(k).tail<4>()).norm());
  }
  return s;
}

}  // namespace

TEST_CASE("lifted quaternions are the FK's rotations, only their signs change") {
  const SerialChain chain = default_robot();
  Rng rng(7);
  const Eigen::MatrixXd Q = sample_configurations(chain, 500, rng);
  const Eigen::MatrixXd fk = chain.forward_batch(Q);
  Eigen::MatrixXd lifted = fk;
  lift_quaternions(chain, Q, lifted);
  int flipped = 0;
  for (Eigen::Index k = 0; k < Q.cols(); ++k) {
    CHECK(lifted.col(k).head<3>() == fk.col(k).head<3>());
    const double d = lifted.col(k).tail<4>().dot(fk.col(k).tail<4>());
    CHECK(std::abs(std::abs(d) - 1) < 1e-12);
    // The continuous branch itself is the same rotation as the FK's.
    const Eigen::Vector4d c = continuous_quaternion(chain, Q.col(k).data());
    CHECK(std::abs(std::abs(c.dot(fk.col(k).tail<4>())) - 1) < 1e-12);
    CHECK(c.dot(lifted.col(k).tail<4>()) > 0);
    flipped += d < 0;
  }
  // Over the iCub arm's whole joint box both branches occur.
  CHECK(flipped > 0);
  CHECK(flipped < Q.cols());
}

TEST_CASE("lifted quaternions are continuous along joint paths; canonical ones jump") {
  const SerialChain chain = default_robot();
  Rng rng(11);
  const Eigen::MatrixXd ends = sample_configurations(chain, 40, rng);
  double worst_lifted_ratio = 0, worst_canonical = 0;
  for (int p = 0; p + 1 < ends.cols(); p += 2) {
    const PathSteps s = steps_along(chain, ends.col(p), ends.col(p + 1), 2000);
    // A rotation by θ about any axis moves its quaternion by 2 sin(θ/4) <= θ/2, and the
    // hand turns by at most the sum of the joints' turns.
    worst_lifted_ratio = std::max(worst_lifted_ratio, s.lifted / (0.5 * s.joint_rad));
    worst_canonical = std::max(worst_canonical, s.canonical);
  }
  CHECK(worst_lifted_ratio <= 1 + 1e-9);
  CHECK(worst_canonical > 1);  // a sign jump: |q - (-q')| ≈ 2
}

TEST_CASE("the branch does not depend on how the chain is written (DH or origin links)") {
  const SerialChain dh = default_robot();
  const SerialChain origins = origin_form(dh);
  Rng rng(3);
  const Eigen::MatrixXd Q = sample_configurations(dh, 300, rng);
  // One global sign at most: each form's factors are continuous, so their ratio is a
  // continuous ±1 on a connected box.
  double sign = 0;
  for (Eigen::Index k = 0; k < Q.cols(); ++k) {
    const double d = continuous_quaternion(dh, Q.col(k).data())
                         .dot(continuous_quaternion(origins, Q.col(k).data()));
    CHECK(std::abs(std::abs(d) - 1) < 1e-9);
    if (k == 0) sign = d > 0 ? 1 : -1;
    CHECK(d * sign > 0);
  }
}
