#include "alcal/select/greedy_design.hpp"

#include <doctest/doctest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "alcal/core/error.hpp"
#include "alcal/core/rng.hpp"

using namespace alcal;

namespace {

Eigen::MatrixXd gaussian(Eigen::Index r, Eigen::Index c, Rng& rng) {
  Eigen::MatrixXd M(r, c);
  for (Eigen::Index i = 0; i < M.size(); ++i) M.data()[i] = rng.normal();
  return M;
}

// Features with unequal column scales (as pose Jacobians in mm and rad), so the
// criteria disagree with plain distance rules.
BlockFeatures random_features(Eigen::Index n, Eigen::Index k, Eigen::Index p, Rng& rng) {
  BlockFeatures f;
  f.rows_per_candidate = k;
  f.Phi = gaussian(n * k, p, rng);
  for (Eigen::Index j = 0; j < p; ++j) f.Phi.col(j) *= std::pow(3.0, double(j % 4) - 1.5);
  return f;
}

double logdet(const Eigen::MatrixXd& A) {
  const Eigen::LLT<Eigen::MatrixXd> llt(A);
  return 2 * llt.matrixLLT().diagonal().array().log().sum();
}

// The information from scratch: λI + measured rows + the picked candidates' blocks.
Eigen::MatrixXd information(double lambda, const BlockFeatures& f, const Eigen::MatrixXd& measured,
                            const std::vector<Eigen::Index>& picked) {
  Eigen::MatrixXd A = lambda * Eigen::MatrixXd::Identity(f.dimension(), f.dimension());
  if (measured.rows()) A += measured.transpose() * measured;
  for (Eigen::Index j : picked) A += f.block(j).transpose() * f.block(j);
  return A;
}

// Each candidate's gain recomputed from scratch: log det(A + ΦᵀΦ) − log det A, or
// tr(A⁻¹W) − tr((A + ΦᵀΦ)⁻¹W), with full p × p factorizations.
Eigen::VectorXd brute_gains(DesignCriterion c, const Eigen::MatrixXd& A, const BlockFeatures& f,
                            const Eigen::MatrixXd& W) {
  Eigen::VectorXd g(f.candidates());
  const double base = c == DesignCriterion::MaxDet ? logdet(A) : A.llt().solve(W).trace();
  for (Eigen::Index i = 0; i < f.candidates(); ++i) {
    const Eigen::MatrixXd Ai = A + f.block(i).transpose() * f.block(i);
    g[i] = c == DesignCriterion::MaxDet ? logdet(Ai) - base : base - Ai.llt().solve(W).trace();
  }
  return g;
}

std::vector<Eigen::Index> brute_greedy(DesignCriterion c, double lambda, const BlockFeatures& f,
                                       const Eigen::MatrixXd& measured, const Eigen::MatrixXd& W,
                                       Eigen::Index picks) {
  std::vector<Eigen::Index> picked;
  std::vector<bool> taken(std::size_t(f.candidates()), false);
  for (Eigen::Index t = 0; t < picks; ++t) {
    const Eigen::VectorXd g = brute_gains(c, information(lambda, f, measured, picked), f, W);
    Eigen::Index best = -1;
    for (Eigen::Index i = 0; i < f.candidates(); ++i)
      if (!taken[std::size_t(i)] && (best < 0 || g[i] > g[best])) best = i;
    taken[std::size_t(best)] = true;
    picked.push_back(best);
  }
  return picked;
}

Eigen::MatrixXd second_moment(const Eigen::MatrixXd& rows) {
  return rows.transpose() * rows / double(rows.rows());
}

}  // namespace

TEST_CASE("greedy maxdet and bait pick what a brute-force greedy recomputing from scratch picks") {
  for (DesignCriterion c : {DesignCriterion::MaxDet, DesignCriterion::Bait})
    for (Eigen::Index k : {Eigen::Index(1), Eigen::Index(7)})
      for (bool with_measured : {false, true})
        for (std::uint64_t seed = 1; seed <= 4; ++seed) {
          CAPTURE(int(c));
          CAPTURE(k);
          CAPTURE(with_measured);
          CAPTURE(seed);
          Rng rng(seed);
          const Eigen::Index p = 12, n = 60;
          const BlockFeatures f = random_features(n, k, p, rng);
          const Eigen::MatrixXd measured =
              with_measured ? gaussian(9, p, rng) : Eigen::MatrixXd(0, p);
          // bait's target: a seeded subsample of the pool's rows
          const Eigen::MatrixXd W = second_moment(f.Phi.topRows(20 * k));
          GreedyDesignOptions o;
          o.criterion = c;
          o.ridge = 1e-2;
          GreedyDesign design(o, f, measured, W);
          std::vector<std::uint8_t> taken(std::size_t(n), 0);
          const auto picks = greedy_picks(design, taken, 15);
          const auto reference = brute_greedy(c, absolute_ridge(f, o.ridge), f, measured, W, 15);
          CHECK(picks == reference);
          if (c == DesignCriterion::MaxDet) {  // the lazy greedy picks the same
            o.lazy = true;
            GreedyDesign lazy(o, f, measured, W);
            REQUIRE(lazy.lazy());
            std::vector<std::uint8_t> lazy_taken(std::size_t(n), 0);
            CHECK(greedy_picks(lazy, lazy_taken, 15) == reference);
          }
        }
}

TEST_CASE("rank-k updates equal full recomputation to 1e-9 after 100 picks") {
  for (DesignCriterion c : {DesignCriterion::MaxDet, DesignCriterion::Bait})
    for (Eigen::Index k : {Eigen::Index(1), Eigen::Index(7)}) {
      CAPTURE(int(c));
      CAPTURE(k);
      Rng rng(11);
      const Eigen::Index p = 40, n = 300;
      const BlockFeatures f = random_features(n, k, p, rng);
      const Eigen::MatrixXd measured = gaussian(5, p, rng);
      const Eigen::MatrixXd W = second_moment(f.Phi);
      GreedyDesignOptions o;
      o.criterion = c;
      GreedyDesign design(o, f, measured, W);
      std::vector<std::uint8_t> taken(std::size_t(n), 0);
      const auto picks = greedy_picks(design, taken, 100);
      const Eigen::MatrixXd A = information(design.ridge(), f, measured, picks);
      const Eigen::MatrixXd P = A.llt().solve(Eigen::MatrixXd::Identity(p, p));
      CHECK((design.covariance() - P).norm() <= 1e-9 * P.norm());
      // Exactly symmetric: the kernels read A⁻¹'s columns as its rows.
      CHECK(design.covariance() == design.covariance().transpose());
      const Eigen::VectorXd g = brute_gains(c, A, f, W);
      // Relative to the largest gain: after 100 picks some gains are tiny differences.
      CHECK((design.gains() - g).cwiseAbs().maxCoeff() <= 1e-9 * g.cwiseAbs().maxCoeff());
      CHECK((design.gains() - g).cwiseAbs().maxCoeff() > 0);  // not the same computation
      if (c == DesignCriterion::MaxDet) {  // lazy: the same picks, the same A⁻¹
        o.lazy = true;
        GreedyDesign lazy(o, f, measured, W);
        std::vector<std::uint8_t> lazy_taken(std::size_t(n), 0);
        CHECK(greedy_picks(lazy, lazy_taken, 100) == picks);
        CHECK((lazy.covariance() - P).norm() <= 1e-9 * P.norm());
        CHECK(lazy.covariance() == lazy.covariance().transpose());
        // Its stored gains bound the current ones from above (submodularity).
        for (Eigen::Index i = 0; i < n; ++i)
          CHECK(lazy.gains()[i] >= g[i] - 1e-9 * g.cwiseAbs().maxCoeff());
        CHECK(lazy.recomputed() < 100 * n);  // laziness saved work
        // Brought up to date, by the deferred rank-k terms (candidates recomputed a few
        // picks ago) or anew (long ago, or never): the gains from scratch.
        std::vector<Eigen::Index> all(static_cast<std::size_t>(n));
        for (Eigen::Index i = 0; i < n; ++i) all[std::size_t(i)] = i;
        lazy.refresh(all);
        CHECK((lazy.gains() - g).cwiseAbs().maxCoeff() <= 1e-9 * g.cwiseAbs().maxCoeff());
      }
    }
}

TEST_CASE("greedy design picks the same for 1 and 2 threads") {
  Rng rng(5);
  const BlockFeatures f = random_features(3000, 6, 20, rng);  // several chunks
  const Eigen::MatrixXd W = second_moment(f.Phi.topRows(600));
  for (DesignCriterion c : {DesignCriterion::MaxDet, DesignCriterion::Bait}) {
    std::vector<std::vector<Eigen::Index>> runs;
    std::vector<Eigen::VectorXd> gains;
    for (int threads : {1, 2, -1, -2}) {  // negative: lazy (maxdet)
      GreedyDesignOptions o;
      o.criterion = c;
      o.threads = std::abs(threads);
      o.lazy = threads < 0;
      if (o.lazy && c == DesignCriterion::Bait) continue;
      GreedyDesign design(o, f, Eigen::MatrixXd(0, 20), W);
      std::vector<std::uint8_t> taken(3000, 0);
      runs.push_back(greedy_picks(design, taken, 30));
      gains.push_back(design.gains());
    }
    CHECK(runs[0] == runs[1]);
    CHECK(gains[0] == gains[1]);  // bitwise
    if (runs.size() == 4) {
      CHECK(runs[2] == runs[0]);
      CHECK(runs[3] == runs[2]);
      CHECK(gains[3] == gains[2]);
    }
  }
}

TEST_CASE("lazy maxdet on wide blocks and long features picks the same, on 1 and 2 threads") {
  // Odd shapes for the blocks' products (p not a multiple of the kernel's 4 lanes, k above
  // its 7 columns and the small matrices' 8 rows) and a p large enough that a batch of
  // recomputations goes to the threads.
  struct Shape {
    Eigen::Index n, k, p, picks;
  };
  for (const Shape s : {Shape{80, 9, 13, 20}, Shape{60, 3, 37, 30}, Shape{400, 7, 161, 40}}) {
    CAPTURE(s.k);
    CAPTURE(s.p);
    Rng rng(std::uint64_t(31 + s.p));
    const BlockFeatures f = random_features(s.n, s.k, s.p, rng);
    const Eigen::MatrixXd measured = gaussian(3, s.p, rng);
    GreedyDesignOptions o;
    o.ridge = 1e-2;
    GreedyDesign eager(o, f, measured);
    std::vector<std::uint8_t> eager_taken(std::size_t(s.n), 0);
    const auto reference = greedy_picks(eager, eager_taken, s.picks);
    if (s.n <= 80)
      CHECK(reference == brute_greedy(DesignCriterion::MaxDet, absolute_ridge(f, o.ridge), f,
                                      measured, Eigen::MatrixXd(), s.picks));
    std::vector<Eigen::VectorXd> gains;
    for (int threads : {1, 2}) {
      o.lazy = true;
      o.threads = threads;
      GreedyDesign lazy(o, f, measured);
      std::vector<std::uint8_t> taken(std::size_t(s.n), 0);
      CHECK(greedy_picks(lazy, taken, s.picks) == reference);
      gains.push_back(lazy.gains());
      std::vector<Eigen::Index> all(static_cast<std::size_t>(s.n));
      for (Eigen::Index i = 0; i < s.n; ++i) all[std::size_t(i)] = i;
      lazy.refresh(all);
      const Eigen::VectorXd& g = eager.gains();
      CHECK((lazy.gains() - g).cwiseAbs().maxCoeff() <= 1e-9 * g.cwiseAbs().maxCoeff());
    }
    CHECK(gains[0] == gains[1]);  // bitwise
  }
}

TEST_CASE("greedy design rejects bad options and shapes") {
  Rng rng(1);
  const BlockFeatures f = random_features(10, 2, 4, rng);
  GreedyDesignOptions o;
  o.ridge = 0;
  CHECK_THROWS_WITH_AS(GreedyDesign(o, f, Eigen::MatrixXd()), doctest::Contains("ridge"),
                       ConfigError);
  o.ridge = 1e-3;
  o.criterion = DesignCriterion::Bait;
  CHECK_THROWS_WITH_AS(GreedyDesign(o, f, Eigen::MatrixXd()), doctest::Contains("target"),
                       ConfigError);
  o.criterion = DesignCriterion::MaxDet;
  CHECK_THROWS_WITH_AS(GreedyDesign(o, f, Eigen::MatrixXd::Zero(3, 5)),
                       doctest::Contains("columns"), ConfigError);
}

TEST_CASE("the exchange pass ends where no single swap improves the criterion") {
  for (DesignCriterion c : {DesignCriterion::MaxDet, DesignCriterion::Bait})
    for (Eigen::Index k : {Eigen::Index(1), Eigen::Index(7)}) {
      CAPTURE(int(c));
      CAPTURE(k);
      Rng rng(21 + std::uint64_t(k));
      const Eigen::Index p = 10, n = 50;
      const BlockFeatures f = random_features(n, k, p, rng);
      const Eigen::MatrixXd measured = gaussian(4, p, rng);
      const Eigen::MatrixXd W = second_moment(f.Phi);
      GreedyDesignOptions o;
      o.criterion = c;
      o.ridge = 1e-2;
      GreedyDesign design(o, f, measured, W);
      std::vector<std::uint8_t> taken(std::size_t(n), 0);
      auto picks = greedy_picks(design, taken, 8);
      // The criterion from scratch: log det A (maxdet) or −tr(A⁻¹W) (bait).
      const double lambda = design.ridge();
      auto value = [&](const std::vector<Eigen::Index>& S) {
        const Eigen::MatrixXd A = information(lambda, f, measured, S);
        return c == DesignCriterion::MaxDet ? logdet(A) : -A.llt().solve(W).trace();
      };
      const double greedy_value = value(picks);
      exchange_picks(design, taken, picks, 50);
      const double exchanged = value(picks);
      CHECK(exchanged >= greedy_value - 1e-12 * std::abs(greedy_value));
      // Brute force: no pick swapped for any unpicked candidate does better.
      double best_swap = -std::numeric_limits<double>::infinity();
      for (std::size_t t = 0; t < picks.size(); ++t)
        for (Eigen::Index i = 0; i < n; ++i) {
          if (std::find(picks.begin(), picks.end(), i) != picks.end()) continue;
          auto S = picks;
          S[t] = i;
          best_swap = std::max(best_swap, value(S));
        }
      CHECK(best_swap <= exchanged + 1e-9 * std::abs(exchanged));
      // The design after removals and additions is still the one of its picks.
      const Eigen::MatrixXd A = information(lambda, f, measured, picks);
      const Eigen::MatrixXd P = A.llt().solve(Eigen::MatrixXd::Identity(p, p));
      CHECK((design.covariance() - P).norm() <= 1e-9 * P.norm());
      CHECK((design.gains() - brute_gains(c, A, f, W)).cwiseAbs().maxCoeff() <=
            1e-9 * design.gains().cwiseAbs().maxCoeff());
      for (Eigen::Index i = 0; i < n; ++i)
        CHECK(bool(taken[std::size_t(i)]) ==
              (std::find(picks.begin(), picks.end(), i) != picks.end()));
    }
}
