#include "alcal/select/model_robust.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "alcal/calib/selection_settings.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/pose.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/select/method_registry.hpp"
#include "alcal/select/selector.hpp"

using namespace alcal;

namespace {

// Poses of `chain` at Q with Gaussian noise: σ_p [mm] on each coordinate, and a rotation
// by a rotation vector with σ_r [rad] on each component.
Eigen::MatrixXd noisy_poses(const DhChain& chain, const Eigen::MatrixXd& Q, double sp, double sr,
                            Rng& rng) {
  Eigen::MatrixXd Y = chain.forward_batch(Q);
  for (Eigen::Index i = 0; i < Y.cols(); ++i) {
    for (int a = 0; a < 3; ++a) Y(a, i) += sp * rng.normal();
    const Eigen::Vector3d w(sr * rng.normal(), sr * rng.normal(), sr * rng.normal());
    const Eigen::Matrix3d R = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() *
                              rotation_from_quaternion(Y.col(i).tail<4>());
    Y.col(i).tail<4>() = quaternion_from_rotation(R);
  }
  return Y;
}

}  // namespace

TEST_CASE("the lack of fit is the residual over the noise, per degree of freedom") {
  const DhChain chain = default_robot();
  Rng rng(3);
  const Eigen::MatrixXd Q = sample_configurations(chain, 4000, rng);
  const double sp = 0.1, sr = 0.001;
  SUBCASE("pure noise gives about 1, within the χ² spread") {
    const Eigen::MatrixXd Y = noisy_poses(chain, Q, sp, sr, rng);
    const LackOfFit f = lack_of_fit(chain, Q, Y, sp, sr, 0);
    CHECK(f.degrees_of_freedom == doctest::Approx(3.0 * 4000));
    const double spread = 3 * std::sqrt(2 / f.degrees_of_freedom);
    CHECK(std::abs(f.position - 1) < spread);
    // The rotation vector's norm² is χ²(3) σ² for small angles.
    CHECK(std::abs(f.rotation - 1) < spread);
    CHECK(plan_robust_design(f).regime == DesignRegime::Parametric);
  }
  SUBCASE("a residual twice the noise gives 4, and the robust regime") {
    const Eigen::MatrixXd Y = noisy_poses(chain, Q, 2 * sp, 2 * sr, rng);
    const LackOfFit f = lack_of_fit(chain, Q, Y, sp, sr, 0);
    CHECK(f.position == doctest::Approx(4).epsilon(0.1));
    CHECK(f.rotation == doctest::Approx(4).epsilon(0.1));
    CHECK(plan_robust_design(f).regime == DesignRegime::Robust);
  }
  SUBCASE("the fitted parameters' degrees of freedom are taken out; too few rows: unknown") {
    const Eigen::MatrixXd Y = noisy_poses(chain, Q.leftCols(10), sp, sr, rng);
    const LackOfFit a = lack_of_fit(chain, Q.leftCols(10), Y, sp, sr, 0);
    const LackOfFit b = lack_of_fit(chain, Q.leftCols(10), Y, sp, sr, 20);
    CHECK(b.degrees_of_freedom == doctest::Approx(20));
    CHECK(b.position == doctest::Approx(a.position * 30 / 20));
    const LackOfFit c = lack_of_fit(chain, Q.leftCols(10), Y, sp, sr, 60);
    CHECK(std::isnan(c.position));
    CHECK(plan_robust_design(c).regime == DesignRegime::Prior);
  }
}

TEST_CASE("the kernel features approximate the Gaussian kernel on the scaled joints") {
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(3, -2), hi = Eigen::VectorXd::Constant(3, 2);
  const KernelFeatures k(lo, hi, 20000, 0.5);
  Rng rng(5);
  for (int t = 0; t < 20; ++t) {
    Eigen::Vector3d a, b;
    for (int j = 0; j < 3; ++j) a[j] = rng.uniform(-2, 2), b[j] = rng.uniform(-2, 2);
    const double exact = std::exp(-((a - b) / 4).squaredNorm() / (2 * 0.25));
    CHECK(std::abs(k.at(a.data()).dot(k.at(b.data())) - exact) < 0.04);
  }
  CHECK_THROWS_AS(KernelFeatures(lo, Eigen::VectorXd::Constant(2, 1)), ConfigError);
}

TEST_CASE("auto without measured poses herds the pool: the picks of a brute-force herding") {
  Rng rng(7);
  Eigen::MatrixXd Q(4, 300);
  for (Eigen::Index i = 0; i < Q.size(); ++i) Q.data()[i] = rng.uniform(-1, 1);
  Eigen::MatrixXd T(4, 3);  // measured, without a kinematic model: still the prior regime
  for (Eigen::Index i = 0; i < T.size(); ++i) T.data()[i] = rng.uniform(-1, 1);
  const Eigen::MatrixXd TY = Eigen::MatrixXd::Zero(7, 3);
  Pool pool(Q);
  SelectorOptions o;
  o.method = Method::Auto;
  SelectionInputs in;
  in.labeled_Q = &T;
  in.labeled_Y = &TY;
  Rng r(1);
  const Selection s = select_from_pool(o, pool, in, 12, r);
  REQUIRE(s.plan);
  CHECK(s.plan->regime == DesignRegime::Prior);

  // Brute force: each pick maximizes mean_j k(q, Q_j) − Σ_design k(q, d) / (n + 1), with
  // the kernel the features give (their products computed pair by pair).
  // The kernel between every pool point and every pool or measured point, pair by pair
  // (computed once: under emulation the pairs are the test's cost).
  const KernelFeatures k(Q.rowwise().minCoeff(), Q.rowwise().maxCoeff());
  std::vector<Eigen::VectorXd> psi_pool, psi_measured;
  for (Eigen::Index i = 0; i < Q.cols(); ++i) psi_pool.push_back(k.at(Q.col(i).data()));
  for (Eigen::Index i = 0; i < T.cols(); ++i) psi_measured.push_back(k.at(T.col(i).data()));
  Eigen::MatrixXd K(Q.cols(), Q.cols()), KT(Q.cols(), T.cols());
  for (Eigen::Index i = 0; i < Q.cols(); ++i) {
    for (Eigen::Index j = 0; j < Q.cols(); ++j)
      K(i, j) = psi_pool[std::size_t(i)].dot(psi_pool[std::size_t(j)]);
    for (Eigen::Index j = 0; j < T.cols(); ++j)
      KT(i, j) = psi_pool[std::size_t(i)].dot(psi_measured[std::size_t(j)]);
  }
  std::vector<Eigen::Index> design;  // the picks so far (pool indices)
  std::vector<bool> taken(300, false);
  for (Eigen::Index pick : s.indices) {
    Eigen::Index best = -1;
    double best_value = -1e300;
    for (Eigen::Index i = 0; i < Q.cols(); ++i) {
      if (taken[std::size_t(i)]) continue;
      double mean = 0, sum = 0;
      for (Eigen::Index j = 0; j < Q.cols(); ++j) mean += K(i, j);
      for (Eigen::Index j = 0; j < T.cols(); ++j) sum += KT(i, j);
      for (Eigen::Index d : design) sum += K(i, d);
      const double v = mean / double(Q.cols()) - sum / double(T.cols() + design.size() + 1);
      if (v > best_value + 1e-12) best_value = v, best = i;
    }
    CHECK(pick == best);
    taken[std::size_t(best)] = true;
    design.push_back(best);
  }
}

TEST_CASE("the method registry drives parsing and validation") {
  for (const MethodInfo& m : selection_methods()) {
    CHECK(method_from_string(m.name) == m.method);
    CHECK(to_string(m.method) == m.name);
    CHECK(needs_model(m.method) == m.needs_network);
    CHECK(is_design_method(m.method) == m.design);
  }
  try {
    method_from_string("nope");
    FAIL("no error");
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()).find(method_names()) != std::string::npos);
  }
  SelectionSettings s;
  s.method = Method::McdDiverse;
  s.mode = SelectionMode::Query;
  CHECK_THROWS_WITH_AS(validate(s), doctest::Contains("pool-mode selector"), FieldError);
  s.method = Method::Auto;
  CHECK_NOTHROW(validate(s));
  s.design.features = FeatureMap::Grad;
  CHECK_THROWS_WITH_AS(validate(s), doctest::Contains("auto chooses its own features"), FieldError);
  s.method = Method::Lcmd;
  s.design.features = FeatureMap::Auto;
  s.design.exchange = true;
  CHECK_THROWS_WITH_AS(validate(s), doctest::Contains("lcmd has no exchange pass"), FieldError);
}
