#include "alcal/opt/direct.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "alcal/core/error.hpp"
#include "alcal/core/rng.hpp"
#ifdef ALCAL_HAVE_NLOPT  // not in cross builds (tools/cross-test)
#include "alcal/opt/nlopt_direct.hpp"
#endif
#include "opt/test_functions.hpp"

using namespace alcal;

namespace {

// Runs an optimizer with an objective that records every point it is asked for.
template <class Minimize>
std::vector<Eigen::VectorXd> record(Minimize minimize, const suite::TestFunction& t,
                                    const DirectOptions& o, DirectResult* result = nullptr) {
  std::vector<Eigen::VectorXd> points;
  const DirectResult r = minimize(
      [&](const Eigen::VectorXd& x) {
        points.push_back(x);
        return t.f(x);
      },
      t.lower, t.upper, o);
  if (result) *result = r;
  return points;
}

DirectOptions until_target(DirectMode mode, const suite::TestFunction& t) {
  DirectOptions o;
  o.mode = mode;
  o.max_evaluations = 0;
  o.max_iterations = 1000000;
  o.target_value = t.f_min + 1e-4 * std::fabs(t.f_min);
  return o;
}

#ifdef ALCAL_HAVE_NLOPT
// A 7-D multimodal objective on the iCub joint box (radians), for the 7-D comparison.
double wavy7(const Eigen::VectorXd& x) {
  double s = 0;
  for (int i = 0; i < 7; ++i)
    s += std::sin(3 * x[i] + i) * std::cos(x[(i + 1) % 7]) + 0.1 * x[i] * x[i];
  return s;
}
#endif

}  // namespace

TEST_CASE("DIRECT needs exactly the published evaluation counts on the standard suite") {
  // Gablonsky's DIRECT 2.0 table: f within 1e-4 (relative) of the known minimum, counted
  // at the end of the iteration that reaches it.
  const long jones[] = {155, 145, 145, 199, 571, 195, 191, 285, 2967};
  const long direct_l[] = {147, 141, 139, 111, 295, 159, 115, 191, 2043};
  const auto functions = suite::all();
  for (std::size_t i = 0; i < functions.size(); ++i) {
    const auto& t = functions[i];
    CAPTURE(t.name);
    DirectResult r;
    record(direct_minimize, t, until_target(DirectMode::Jones, t), &r);
    CHECK(r.evaluations == jones[i]);
    CHECK(r.why == StopReason::TargetReached);
    CHECK(r.f <= t.f_min + 1e-4 * std::fabs(t.f_min));
    CHECK(std::abs(t.f(r.x) - r.f) == 0.0);
    record(direct_minimize, t, until_target(DirectMode::LocallyBiased, t), &r);
    CHECK(r.evaluations == direct_l[i]);
  }
}

#ifdef ALCAL_HAVE_NLOPT
TEST_CASE(
    "the first 3000 points equal NLopt's ORIG_DIRECT and ORIG_DIRECT_L on the suite and a 7-D "
    "box") {
  auto functions = suite::all();
  functions.push_back({"wavy7", Eigen::VectorXd(7), Eigen::VectorXd(7), 0, wavy7});
  functions.back().lower << -1.65, 0, -0.63, 0.27, -1.57, -1.57, -0.35;
  functions.back().upper << 0.16, 2.8, 1.39, 1.85, 1.57, 0, 0.69;
  for (DirectMode mode : {DirectMode::Jones, DirectMode::LocallyBiased})
    for (const auto& t : functions) {
      CAPTURE(t.name);
      CAPTURE(int(mode));
      DirectOptions o;
      o.mode = mode;
      o.max_evaluations = 3000;
      const auto ours = record(direct_minimize, t, o);
      const auto ref =
          record(nlopt_direct_minimize, t, o);  // NLopt may overshoot: compare the prefix
      REQUIRE(ours.size() == 3000);
      REQUIRE(ref.size() >= 3000);
      std::size_t same = 0;
      while (same < 3000 && ours[same] == ref[same]) ++same;
      CHECK(same == 3000);
    }
}
#endif

TEST_CASE("the first division samples the center, then c +- e_i/3 in every dimension") {
  for (int n : {1, 2, 5, 9}) {
    std::vector<Eigen::VectorXd> pts;
    DirectOptions o;
    o.max_evaluations = 2 * n + 1;
    direct_minimize(
        [&](const Eigen::VectorXd& x) {
          pts.push_back(x);
          return x.squaredNorm();
        },
        Eigen::VectorXd::Zero(n), Eigen::VectorXd::Ones(n), o);
    REQUIRE(int(pts.size()) == 2 * n + 1);
    CHECK(pts[0] == Eigen::VectorXd::Constant(n, 0.5));
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd plus = Eigen::VectorXd::Constant(n, 0.5), minus = plus;
      plus[i] += 1.0 / 3;
      minus[i] -= 1.0 / 3;
      CHECK((pts[std::size_t(1 + 2 * i)] - plus).norm() < 1e-15);
      CHECK((pts[std::size_t(2 + 2 * i)] - minus).norm() < 1e-15);
    }
  }
}

TEST_CASE("an evaluation budget is met exactly and a run is a prefix of a longer one") {
  const auto t = suite::all()[4];  // hartman6, n = 6
  DirectOptions o;
  o.max_evaluations = 5000;
  const auto longer = record(direct_minimize, t, o);
  for (long budget : {1L, 13L, 14L, 100L, 2000L}) {
    o.max_evaluations = budget;
    DirectResult r;
    const auto pts = record(direct_minimize, t, o, &r);
    CHECK(long(pts.size()) == budget);
    CHECK(r.evaluations == budget);
    CHECK(r.why == StopReason::EvaluationBudget);
    for (std::size_t i = 0; i < pts.size(); ++i) CHECK(pts[i] == longer[i]);
  }
  o.max_evaluations = 0;
  o.max_iterations = 3;
  DirectResult r;
  record(direct_minimize, t, o, &r);
  CHECK(r.why == StopReason::IterationBudget);
  CHECK(r.iterations == 3);
}

TEST_CASE("NaN and infinite values never become the optimum nor crash the search") {
  // NaN on half the box, -inf on a slab, the true minimum at (0.8, 0.8).
  auto f = [](const Eigen::VectorXd& x) {
    if (x[0] < 0.5) return std::numeric_limits<double>::quiet_NaN();
    if (x[1] < 0.2) return -std::numeric_limits<double>::infinity();
    return (x - Eigen::Vector2d(0.8, 0.8)).squaredNorm();
  };
  DirectOptions o;
  o.max_evaluations = 3000;
  const DirectResult r = direct_minimize(f, Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1), o);
  CHECK(std::isfinite(r.f));
  CHECK(r.f < 1e-4);
  CHECK(r.x[0] >= 0.5);
  // Everything infeasible: the search still runs to its budget, with no optimum.
  const DirectResult none = direct_minimize([](const Eigen::VectorXd&) { return std::nan(""); },
                                            Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1), o);
  CHECK(none.evaluations == 3000);
  CHECK(none.f == std::numeric_limits<double>::infinity());
}

TEST_CASE("a constant function and a minimum of exactly 0 are handled") {
  DirectOptions o;
  o.max_evaluations = 1000;
  const DirectResult c = direct_minimize([](const Eigen::VectorXd&) { return 2.5; },
                                         Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1), o);
  CHECK(c.f == 2.5);
  CHECK(c.evaluations == 1000);
  CHECK(c.x == Eigen::Vector3d(0, 0, 0));  // the first point with the best value: the center
  // f* = 0 at a point that is not a sample point early on; epsilon_abs keeps the search global.
  o.epsilon_abs = 1e-8;
  const DirectResult z = direct_minimize(
      [](const Eigen::VectorXd& x) { return (x - Eigen::Vector2d(0.3, -0.7)).squaredNorm(); },
      Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 1), o);
  CHECK(z.f < 1e-5);
}

TEST_CASE("DIRECT options and bounds are validated") {
  DirectOptions o;
  o.epsilon = -1;
  CHECK_THROWS_AS(validate(o), ConfigError);
  o = {};
  o.max_evaluations = 0;
  CHECK_THROWS_WITH_AS(validate(o), doctest::Contains("no stopping rule"), ConfigError);
  CHECK_THROWS_WITH_AS(direct_minimize([](const Eigen::VectorXd&) { return 0.0; },
                                       Eigen::Vector2d(0, 1), Eigen::Vector2d(1, 1), {}),
                       "direct_minimize: bound 1: need finite lower < upper", ConfigError);
}
