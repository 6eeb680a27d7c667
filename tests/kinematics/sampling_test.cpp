#include "alcal/kinematics/sampling.hpp"

#include <doctest/doctest.h>

#include <cmath>

#include "alcal/core/error.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/true_robot.hpp"

using namespace alcal;

TEST_CASE("samples lie within the limits with uniform mean and variance") {
  const DhChain c = default_robot();
  Rng rng(42);
  const int n = 100000;
  const Eigen::MatrixXd Q = sample_configurations(c, n, rng);
  for (int j = 0; j < c.dof(); ++j) {
    const double lo = c.lower()[j], hi = c.upper()[j], w = hi - lo;
    CHECK(Q.row(j).minCoeff() >= lo);
    CHECK(Q.row(j).maxCoeff() < hi);
    const double mean = Q.row(j).mean();
    const double var = (Q.row(j).array() - mean).square().sum() / (n - 1);
    const double sd_mean = w / std::sqrt(12.0 * n);
    // Var of the sample variance of U(0,w): (w^4/80 - w^4/144)/n.
    const double sd_var = std::sqrt((1.0 / 80 - 1.0 / 144) / n) * w * w;
    CHECK(std::abs(mean - (lo + hi) / 2) < 4 * sd_mean);
    CHECK(std::abs(var - w * w / 12) < 4 * sd_var);
  }
}

TEST_CASE("the same seed gives the same configurations, another seed others") {
  const DhChain c = default_robot();
  Rng a(7), b(7), d(8);
  const Eigen::MatrixXd A = sample_configurations(c, 1000, a);
  CHECK(A == sample_configurations(c, 1000, b));
  CHECK(A != sample_configurations(c, 1000, d));
}

TEST_CASE(
    "perturbation with zero sigmas is the nominal robot and measurement noise has its sigma") {
  const DhChain c = default_robot();
  Rng rng(1);
  const DhChain same = perturb(c, {}, rng);
  const double q[7] = {-0.5, 1.0, 0.3, 1.2, 0.1, -0.6, 0.2};
  CHECK(same.forward(q).t == c.forward(q).t);
  const DhChain other =
      perturb(c, {.a_mm = 1, .d_mm = 1, .alpha_deg = 0.5, .offset_deg = 0.5}, rng);
  CHECK((other.forward(q).t - c.forward(q).t).norm() > 0.1);
  MeasurementNoise noise{.position_mm = 2.0, .rotation_deg = 0};
  double sum2 = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i)
    sum2 += (measure(c, q, noise, rng).head<3>() - c.forward(q).t).squaredNorm();
  CHECK(std::sqrt(sum2 / (3 * n)) == doctest::Approx(2.0).epsilon(0.03));
  CHECK_THROWS_AS(validate(MeasurementNoise{-1, 0}), ConfigError);
}
