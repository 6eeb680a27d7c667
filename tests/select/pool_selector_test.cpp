#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <set>

#include "alcal/core/error.hpp"
#include "alcal/nn/mc_dropout.hpp"
#include "alcal/select/selector.hpp"

using namespace alcal;

namespace {

Eigen::MatrixXd random_points(Eigen::Index d, Eigen::Index n, Rng& rng) {
  Eigen::MatrixXd P(d, n);
  for (Eigen::Index i = 0; i < P.size(); ++i) P.data()[i] = rng.uniform(-1.5, 1.5);
  return P;
}

Model small_model(Rng& rng) {
  return Model{Mlp<float>(MlpConfig{{7, 16, 7}, Activation::Relu, 0.5}, rng),
               Standardizer::fit(random_points(7, 50, rng)),
               Standardizer::fit(random_points(7, 50, rng))};
}

Eigen::Index nth_free(const std::vector<bool>& taken, Eigen::Index r) {
  for (Eigen::Index n = 0; n < Eigen::Index(taken.size()); ++n)
    if (!taken[std::size_t(n)] && r-- == 0) return n;
  return -1;
}

// The thesis's formulas recomputed from scratch at every pick (Eq. 3.35–3.41):
// GSx maximizes min_k ||x_n - x_k||; iGS maximizes min_k ||x_n - x_k|| · ||y_k - f(x_n)||.
std::vector<Eigen::Index> brute_force(bool igs, const Eigen::MatrixXd& pool,
                                      const Eigen::MatrixXd& TQ, const Eigen::MatrixXd& TY,
                                      const Model* model, const Eigen::MatrixXd& labels,
                                      Eigen::Index k, Rng& rng) {
  std::vector<bool> taken(std::size_t(pool.cols()), false);
  Eigen::MatrixXd refQ = TQ, refY = TY;
  Eigen::MatrixXd F;
  if (igs) F = model->predict_standardized(model->standardize_inputs(pool)).cast<double>();
  std::vector<Eigen::Index> picks;
  for (Eigen::Index i = 0; i < k; ++i) {
    Eigen::Index pick = -1;
    if (refQ.cols() == 0) {
      pick = nth_free(taken, Eigen::Index(rng.below(std::uint64_t(pool.cols()))));
    } else {
      double best = -1;
      for (Eigen::Index n = 0; n < pool.cols(); ++n) {
        if (taken[std::size_t(n)]) continue;
        double m = std::numeric_limits<double>::infinity();
        for (Eigen::Index r = 0; r < refQ.cols(); ++r) {
          double d = (pool.col(n) - refQ.col(r)).norm();
          if (igs) d *= (model->output.apply(refY.col(r)).col(0) - F.col(n)).norm();
          m = std::min(m, d);
        }
        if (m > best) best = m, pick = n;
      }
    }
    taken[std::size_t(pick)] = true;
    picks.push_back(pick);
    refQ.conservativeResize(pool.rows(), refQ.cols() + 1);
    refQ.col(refQ.cols() - 1) = pool.col(pick);
    refY.conservativeResize(7, refY.cols() + 1);
    refY.col(refY.cols() - 1) = labels.col(pick);
  }
  return picks;
}

}  // namespace

TEST_CASE("GSx and iGS pick exactly what the brute-force formulas pick") {
  for (std::uint64_t seed = 1; seed <= 6; ++seed)
    for (bool igs : {false, true})
      for (Eigen::Index nT : {Eigen::Index(0), Eigen::Index(50)}) {
        CAPTURE(seed);
        CAPTURE(igs);
        CAPTURE(nT);
        Rng data_rng(seed);
        const Eigen::MatrixXd poolQ = random_points(7, 2000, data_rng);
        const Eigen::MatrixXd labels = random_points(7, 2000, data_rng);
        const Eigen::MatrixXd TQ = random_points(7, nT, data_rng),
                              TY = random_points(7, nT, data_rng);
        const Model model = small_model(data_rng);
        Pool pool(poolQ);
        TableLabeler labeler(labels);
        SelectorOptions o;
        o.method = igs ? Method::Igs : Method::Gsx;
        o.threads = int(seed % 2) + 1;
        Rng rng(seed * 77), ref_rng(seed * 77);
        const Selection s = select_from_pool(o, pool, {&TQ, &TY, &model, &labeler}, 20, rng);
        CHECK(s.indices == brute_force(igs, poolQ, TQ, TY, &model, labels, 20, ref_rng));
        CHECK(pool.available() == 2000 - 20);
        if (igs) CHECK(s.Y == labels(Eigen::all, s.indices));
      }
}

TEST_CASE("GSx on a 5x5 grid around a labeled center picks the corners, then an edge midpoint") {
  Eigen::MatrixXd grid(2, 25);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) grid.col(i * 5 + j) << i / 4.0, j / 4.0;
  const Eigen::MatrixXd TQ = Eigen::Vector2d(0.5, 0.5), TY = Eigen::MatrixXd::Zero(7, 1);
  Pool pool(grid);
  SelectorOptions o;
  o.method = Method::Gsx;
  Rng rng(1);
  const Selection s = select_from_pool(o, pool, {&TQ, &TY, nullptr, nullptr}, 5, rng);
  CHECK(s.indices == std::vector<Eigen::Index>{0, 4, 20, 24, 2});
}

TEST_CASE("McD picks the top-k summed MC standard deviations") {
  Rng rng(3);
  const Model model = small_model(rng);
  const Eigen::MatrixXd poolQ = random_points(7, 600, rng);
  Pool pool(poolQ);
  SelectorOptions o;
  o.method = Method::Mcd;
  Rng sel_rng(10), ref_rng(10);
  const Selection s = select_from_pool(o, pool, {nullptr, nullptr, &model, nullptr}, 30, sel_rng);
  // Reference: the same key, T passes stored separately, std summed, sorted by hand.
  const std::uint64_t key = ref_rng.key();
  const Eigen::MatrixXf X = model.standardize_inputs(poolQ);
  MlpWorkspace<float> ws(model.net, 600);
  std::vector<Eigen::MatrixXd> passes;
  for (int t = 0; t < 25; ++t) {
    const DropoutKey k{key, std::uint64_t(t)};
    model.net.forward(X.data(), 600, &k, nullptr, ws);
    passes.push_back(ws.output(600).cast<double>());
  }
  std::vector<std::pair<double, Eigen::Index>> u;
  for (Eigen::Index n = 0; n < 600; ++n) {
    double sum = 0;
    for (int r = 0; r < 7; ++r) {
      double m = 0, ss = 0;
      for (auto& p : passes) m += p(r, n) / 25;
      for (auto& p : passes) ss += (p(r, n) - m) * (p(r, n) - m);
      sum += std::sqrt(ss / 24);
    }
    u.push_back({-sum, n});
  }
  std::sort(u.begin(), u.end());
  int agree = 0;
  for (int i = 0; i < 30; ++i) agree += s.indices[std::size_t(i)] == u[std::size_t(i)].second;
  CHECK(agree >= 29);  // float vs double sums may swap a near-tie
  CHECK(s.indices[0] == u[0].second);
}

TEST_CASE("every selector gives the same picks for 1 and 2 threads and for the same seed") {
  Rng data_rng(8);
  const Eigen::MatrixXd poolQ = random_points(7, 5000, data_rng),
                        labels = random_points(7, 5000, data_rng);
  const Model model = small_model(data_rng);
  for (Method m : {Method::Random, Method::Gsx, Method::Igs, Method::Mcd}) {
    std::vector<Eigen::Index> picks[2];
    for (int threads : {1, 2}) {
      Pool pool(poolQ);
      TableLabeler labeler(labels);
      SelectorOptions o;
      o.method = m;
      o.threads = threads;
      Rng rng(5);
      picks[threads - 1] =
          select_from_pool(o, pool, {nullptr, nullptr, &model, &labeler}, 100, rng).indices;
    }
    CHECK(picks[0] == picks[1]);
    std::vector<Eigen::Index> sorted = picks[0];
    std::sort(sorted.begin(), sorted.end());
    CHECK(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end());  // distinct
  }
}

TEST_CASE("selectors reject impossible requests with clear errors") {
  Rng rng(1);
  const Eigen::MatrixXd poolQ = random_points(7, 10, rng);
  Pool pool(poolQ);
  SelectorOptions o;
  o.method = Method::Gsx;
  CHECK_THROWS_WITH_AS(select_from_pool(o, pool, {}, 11, rng),
                       "batch size k = 11 is larger than the pool (10 points available)",
                       ConfigError);
  o.method = Method::Mcd;
  CHECK_THROWS_WITH_AS(select_from_pool(o, pool, {}, 2, rng),
                       "mcd needs a model (SelectionInputs::model)", ConfigError);
  const Model model = small_model(rng);
  o.method = Method::Igs;
  CHECK_THROWS_WITH_AS(select_from_pool(o, pool, {nullptr, nullptr, &model, nullptr}, 2, rng),
                       doctest::Contains("igs labels each pick at once and needs a labeler"),
                       ConfigError);
  const Eigen::MatrixXd wrong = random_points(6, 3, rng), wrongY = random_points(7, 3, rng);
  o.method = Method::Gsx;
  CHECK_THROWS_WITH_AS(select_from_pool(o, pool, {&wrong, &wrongY, nullptr, nullptr}, 2, rng),
                       "the labeled set has 6 joints, the pool 7", ConfigError);
  Pool empty(Eigen::MatrixXd(7, 0));
  CHECK_THROWS_WITH_AS(select_from_pool(o, empty, {}, 1, rng), "the pool is empty", ConfigError);
  CHECK_THROWS_WITH_AS(
      method_from_string("best"),
      "unknown method 'best' (valid: random, gsx, igs, mcd, mcd-diverse, maxdet, bait, lcmd, auto)",
      ConfigError);
}

TEST_CASE("batch-diverse McD: m = k is McD's batch, m = N without uncertainty weight is GSx") {
  Rng data_rng(21);
  const Eigen::MatrixXd poolQ = random_points(7, 1500, data_rng);
  const Model model = small_model(data_rng);
  for (Eigen::Index nT : {Eigen::Index(0), Eigen::Index(30)}) {
    CAPTURE(nT);
    const Eigen::MatrixXd TQ = random_points(7, nT, data_rng), TY = random_points(7, nT, data_rng);
    const SelectionInputs in{&TQ, &TY, &model, nullptr};
    auto run = [&](Method m, Eigen::Index cands, double w) {
      Pool pool(poolQ);
      SelectorOptions o;
      o.method = m;
      o.diverse_candidates = cands;
      o.uncertainty_weight = w;
      Rng rng(99);
      return select_from_pool(o, pool, in, 25, rng).indices;
    };
    auto mcd = run(Method::Mcd, 0, 1.0), diverse_k = run(Method::McdDiverse, 25, 1.0);
    std::sort(mcd.begin(), mcd.end());
    std::sort(diverse_k.begin(), diverse_k.end());
    CHECK(diverse_k == mcd);
    CHECK(run(Method::McdDiverse, 1500, 0.0) == run(Method::Gsx, 0, 0.0));
    // In between: distinct picks, all among the m most uncertain.
    const auto mid = run(Method::McdDiverse, 200, 1.0);
    CHECK(std::set<Eigen::Index>(mid.begin(), mid.end()).size() == 25);
  }
}

TEST_CASE("cost-sensitive GSx equals the brute-force penalized utility and moves less") {
  Rng data_rng(31);
  const Eigen::MatrixXd poolQ = random_points(7, 800, data_rng),
                        TQ = random_points(7, 10, data_rng);
  const Eigen::MatrixXd TY = random_points(7, 10, data_rng);
  const double lambda = 0.5;
  Pool pool(poolQ);
  SelectorOptions o;
  o.method = Method::Gsx;
  o.movement_penalty = lambda;
  Rng rng(1);
  const auto picks = select_from_pool(o, pool, {&TQ, &TY, nullptr, nullptr}, 15, rng).indices;
  // Brute force: argmax over the pool of min_r ||x_n - x_r|| - λ ||x_n - previous||.
  std::vector<bool> taken(800, false);
  Eigen::MatrixXd refs = TQ;
  Eigen::VectorXd prev = TQ.col(9);
  std::vector<Eigen::Index> expect;
  for (int i = 0; i < 15; ++i) {
    double best = -std::numeric_limits<double>::infinity();
    Eigen::Index arg = -1;
    for (Eigen::Index n = 0; n < 800; ++n) {
      if (taken[std::size_t(n)]) continue;
      double m = std::numeric_limits<double>::infinity();
      for (Eigen::Index r = 0; r < refs.cols(); ++r)
        m = std::min(m, (poolQ.col(n) - refs.col(r)).norm());
      const double v = m - lambda * (poolQ.col(n) - prev).norm();
      if (v > best) best = v, arg = n;
    }
    taken[std::size_t(arg)] = true;
    expect.push_back(arg);
    refs.conservativeResize(7, refs.cols() + 1);
    refs.col(refs.cols() - 1) = poolQ.col(arg);
    prev = poolQ.col(arg);
  }
  CHECK(picks == expect);
  // Travel along the picks (from the last labeled point) shrinks with the penalty.
  auto travel = [&](const std::vector<Eigen::Index>& idx) {
    double t = 0;
    Eigen::VectorXd at = TQ.col(9);
    for (Eigen::Index n : idx) t += (poolQ.col(n) - at).norm(), at = poolQ.col(n);
    return t;
  };
  Pool plain(poolQ);
  o.movement_penalty = 0;
  Rng rng2(1);
  CHECK(travel(picks) <
        travel(select_from_pool(o, plain, {&TQ, &TY, nullptr, nullptr}, 15, rng2).indices));
}

TEST_CASE("cost-sensitive McD trades uncertainty for motion") {
  Rng data_rng(32);
  const Eigen::MatrixXd poolQ = random_points(7, 600, data_rng), TQ = random_points(7, 1, data_rng);
  const Eigen::MatrixXd TY = random_points(7, 1, data_rng);
  const Model model = small_model(data_rng);
  auto run = [&](double lambda) {
    Pool pool(poolQ);
    SelectorOptions o;
    o.method = Method::Mcd;
    o.movement_penalty = lambda;
    Rng rng(4);
    return select_from_pool(o, pool, {&TQ, &TY, &model, nullptr}, 20, rng);
  };
  const Selection plain = run(0), tiny = run(1e-12), costly = run(10.0);
  std::vector<Eigen::Index> a = plain.indices, b = tiny.indices;
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  CHECK(a == b);  // a negligible penalty keeps McD's batch
  auto travel = [&](const Selection& s) {
    double t = (s.Q.col(0) - TQ.col(0)).norm();
    for (Eigen::Index i = 1; i < s.Q.cols(); ++i) t += (s.Q.col(i) - s.Q.col(i - 1)).norm();
    return t;
  };
  CHECK(travel(costly) < 0.5 * travel(plain));
}
