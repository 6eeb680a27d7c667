#include "alcal/select/lcmd.hpp"

#include <doctest/doctest.h>

#include <limits>

#include "alcal/core/error.hpp"
#include "alcal/core/rng.hpp"

using namespace alcal;

namespace {

BlockFeatures random_blocks(Eigen::Index n, Eigen::Index k, Eigen::Index p, Rng& rng) {
  BlockFeatures f;
  f.rows_per_candidate = k;
  f.Phi.resize(n * k, p);
  for (Eigen::Index i = 0; i < f.Phi.size(); ++i) f.Phi.data()[i] = rng.normal();
  // Unequal column scales and a few clumps, so clusters differ in size.
  // (Not on an empty matrix: a column of it would offset a null pointer.)
  for (Eigen::Index j = 0; j < p && n > 0; ++j) f.Phi.col(j) *= 1.0 + double(j % 3);
  for (Eigen::Index i = 0; i < n; i += 5) f.block(i).array() += 3.0;
  return f;
}

// LCMD from scratch at every pick: every candidate's nearest centre by direct distances,
// cluster sizes by summation, the farthest member of the largest cluster.
std::vector<Eigen::Index> brute_lcmd(const BlockFeatures& f, const BlockFeatures& measured,
                                     Eigen::Index picks) {
  const Eigen::Index n = f.candidates();
  std::vector<Eigen::MatrixXd> centres;
  for (Eigen::Index c = 0; c < measured.candidates(); ++c) centres.push_back(measured.block(c));
  std::vector<bool> taken(std::size_t(n), false);
  std::vector<Eigen::Index> out;
  for (Eigen::Index t = 0; t < picks; ++t) {
    std::vector<double> d(static_cast<std::size_t>(n));
    std::vector<Eigen::Index> at(std::size_t(n), -1);
    for (Eigen::Index i = 0; i < n; ++i) {
      d[std::size_t(i)] =
          centres.empty() ? f.block(i).squaredNorm() : std::numeric_limits<double>::infinity();
      for (std::size_t c = 0; c < centres.size(); ++c) {
        const double dc = (f.block(i) - centres[c]).squaredNorm();
        if (dc < d[std::size_t(i)]) d[std::size_t(i)] = dc, at[std::size_t(i)] = Eigen::Index(c);
      }
    }
    std::vector<double> size(centres.size() + 1, 0.0);
    for (Eigen::Index i = 0; i < n; ++i)
      if (!taken[std::size_t(i)]) size[std::size_t(at[std::size_t(i)] + 1)] += d[std::size_t(i)];
    std::size_t big = 0;
    for (std::size_t c = 1; c < size.size(); ++c)
      if (size[c] > size[big]) big = c;
    Eigen::Index best = -1;
    for (Eigen::Index i = 0; i < n; ++i)
      if (!taken[std::size_t(i)] && at[std::size_t(i)] + 1 == Eigen::Index(big) &&
          (best < 0 || d[std::size_t(i)] > d[std::size_t(best)]))
        best = i;
    taken[std::size_t(best)] = true;
    out.push_back(best);
    centres.push_back(f.block(best));
  }
  return out;
}

}  // namespace

TEST_CASE("lcmd picks what a brute-force LCMD recomputing every distance picks") {
  for (Eigen::Index k : {Eigen::Index(1), Eigen::Index(7)})
    for (Eigen::Index m : {Eigen::Index(0), Eigen::Index(6)})
      for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        CAPTURE(k);
        CAPTURE(m);
        CAPTURE(seed);
        Rng rng(seed);
        const BlockFeatures f = random_blocks(700, k, 9, rng);  // two chunks
        const BlockFeatures measured = random_blocks(m, k, 9, rng);
        Lcmd lcmd(f, measured);
        std::vector<std::uint8_t> taken(700, 0);
        const auto picks = lcmd_picks(lcmd, taken, 25);
        CHECK(picks == brute_lcmd(f, measured, 25));
        // Every candidate's distance is the one to its nearest centre.
        for (Eigen::Index i = 0; i < 700; i += 37) {
          const auto [d, c] = lcmd.nearest(f.block(i));
          CHECK(lcmd.distances()[i] == doctest::Approx(d).epsilon(1e-12));
          CHECK(lcmd.assignment()[std::size_t(i)] == c);
        }
      }
}

TEST_CASE("lcmd picks the same for 1 and 2 threads and rejects bad shapes") {
  Rng rng(4);
  const BlockFeatures f = random_blocks(3000, 6, 16, rng);
  const BlockFeatures measured = random_blocks(40, 6, 16, rng);
  std::vector<std::vector<Eigen::Index>> runs;
  for (int threads : {1, 2}) {
    Lcmd lcmd(f, measured, threads);
    std::vector<std::uint8_t> taken(3000, 0);
    runs.push_back(lcmd_picks(lcmd, taken, 40));
  }
  CHECK(runs[0] == runs[1]);
  const BlockFeatures other = random_blocks(3, 6, 5, rng);
  CHECK_THROWS_AS(Lcmd(f, other), ConfigError);
  CHECK_THROWS_AS(Lcmd(f, measured, 0), ConfigError);
  Lcmd lcmd(f, measured);
  std::vector<std::uint8_t> all(3000, 1);
  CHECK(lcmd.next(all) == -1);
  CHECK_THROWS_AS(lcmd_picks(lcmd, all, 1), ConfigError);
  CHECK_THROWS_AS(lcmd.add_block(Eigen::MatrixXd::Zero(6, 5)), ConfigError);
}
