#include "alcal/select/route.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <limits>
#include <numeric>

#include "alcal/core/rng.hpp"

using namespace alcal;

namespace {
Eigen::MatrixXd random_configs(Eigen::Index n, Rng& rng) {
  Eigen::MatrixXd Q(7, n);
  for (Eigen::Index i = 0; i < Q.size(); ++i) Q.data()[i] = rng.uniform(-1.5, 1.5);
  return Q;
}
}  // namespace

TEST_CASE("the exact route equals the brute-force optimum on small batches") {
  Rng rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Index n = 3 + trial % 5;  // 3..7 configurations
    const Eigen::MatrixXd Q = random_configs(n, rng);
    const Eigen::VectorXd start = random_configs(1, rng).col(0);
    for (const Eigen::VectorXd* s : {static_cast<const Eigen::VectorXd*>(nullptr), &start}) {
      std::vector<Eigen::Index> perm(static_cast<std::size_t>(n));
      std::iota(perm.begin(), perm.end(), Eigen::Index(0));
      double best = std::numeric_limits<double>::infinity();
      do best = std::min(best, joint_travel(Q, perm, s));
      while (std::next_permutation(perm.begin(), perm.end()));
      CHECK(joint_travel(Q, short_route(Q, s), s) == doctest::Approx(best).epsilon(1e-12));
    }
  }
}

TEST_CASE("nearest neighbour + 2-opt never lengthens pick order and is 2-opt optimal") {
  Rng rng(5);
  for (Eigen::Index n : {12, 40, 250}) {
    const Eigen::MatrixXd Q = random_configs(n, rng);
    const auto route = short_route(Q, nullptr, 0);  // force the heuristic
    std::vector<Eigen::Index> sorted = route;
    std::sort(sorted.begin(), sorted.end());
    for (Eigen::Index i = 0; i < n; ++i) CHECK(sorted[std::size_t(i)] == i);  // a permutation
    const double len = joint_travel(Q, route);
    CHECK(len <= joint_travel(Q));
    if (n == 250)
      MESSAGE("250 random configurations: route " << len << " rad vs pick order "
                                                  << joint_travel(Q));
    // No single 2-opt reversal shortens it.
    for (std::size_t i = 0; i + 1 < route.size(); ++i)
      for (std::size_t j = i + 1; j < route.size(); ++j) {
        auto r = route;
        std::reverse(r.begin() + std::ptrdiff_t(i), r.begin() + std::ptrdiff_t(j) + 1);
        CHECK(joint_travel(Q, r) >= len - 1e-9);
      }
  }
}

TEST_CASE("travel and route time by hand") {
  Eigen::MatrixXd Q(2, 3);
  Q << 0, 1, 1,  //
      0, 0, 2;
  CHECK(joint_travel(Q) == 3.0);                      // |1|+|0| then |0|+|2|
  CHECK(route_time(Q, 0.5) == doctest::Approx(6.0));  // max 1 then max 2, at 0.5 rad/s
  const Eigen::VectorXd start = Eigen::Vector2d(1, 2);
  CHECK(joint_travel(Q, {2, 1, 0}, &start) == 3.0);  // 0 + 2 + 1
}
