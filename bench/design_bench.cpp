// Greedy design selectors on jacobian features (p = 32 for the iCub arm): 250 picks from a
// pool of 20 000, and the naive greedy that refactors A + Φ_iᵀΦ_i for every candidate at
// every pick, for the ratio (items = picks; compare the time per item).
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>

#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/select/greedy_design.hpp"
#include "alcal/select/jacobian_features.hpp"
#include "alcal/select/lcmd.hpp"
#include "alcal/select/network_features.hpp"

using namespace alcal;

namespace {
const BlockFeatures& pool_features() {
  static const BlockFeatures f = [] {
    const DhChain robot = default_robot();
    Rng rng(1);
    const Eigen::MatrixXd Q = sample_configurations(robot, 20000, rng);
    return JacobianFeatures(robot, Q.leftCols(500)).features(Q, 2);
  }();
  return f;
}

// Greedy picks of `state.range(0)` poses from the pool features f, the prior W from the
// first 2000 candidates' blocks; items: picks × items_per_pick.
void run_greedy(benchmark::State& state, const BlockFeatures& f, DesignCriterion c, bool lazy,
                std::int64_t items_per_pick) {
  const Eigen::Index rows = f.rows_per_candidate * 2000;
  const Eigen::MatrixXd W = f.Phi.topRows(rows).transpose() * f.Phi.topRows(rows) / 2000.0;
  GreedyDesignOptions o;
  o.criterion = c;
  o.threads = int(state.range(1));
  o.lazy = lazy;
  double recomputed = 0;
  for (auto _ : state) {
    GreedyDesign design(o, f, Eigen::MatrixXd(0, f.dimension()), W);
    std::vector<std::uint8_t> taken(std::size_t(f.candidates()), 0);
    const auto picks = greedy_picks(design, taken, state.range(0));
    benchmark::DoNotOptimize(picks.data());
    recomputed = double(design.recomputed());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0) * items_per_pick);
  if (lazy) state.counters["recomputed_per_pick"] = recomputed / double(state.range(0));
}

void run_design(benchmark::State& state, DesignCriterion c, bool lazy = false) {
  run_greedy(state, pool_features(), c, lazy, 1);
}
}  // namespace

static void BM_MaxDetJacobian(benchmark::State& s) { run_design(s, DesignCriterion::MaxDet); }
static void BM_BaitJacobian(benchmark::State& s) { run_design(s, DesignCriterion::Bait); }
// What the selector runs for maxdet without a movement penalty or exchange pass.
static void BM_MaxDetJacobianLazy(benchmark::State& s) {
  run_design(s, DesignCriterion::MaxDet, true);
}
BENCHMARK(BM_MaxDetJacobianLazy)
    ->ArgNames({"picks", "threads"})
    ->Args({250, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_MaxDetJacobian)
    ->ArgNames({"picks", "threads"})
    ->Args({250, 1})
    ->Args({250, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_BaitJacobian)
    ->ArgNames({"picks", "threads"})
    ->Args({250, 1})
    ->Args({250, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

static void BM_MaxDetNaive(benchmark::State& state) {
  const BlockFeatures& f = pool_features();
  const Eigen::Index p = f.dimension();
  for (auto _ : state) {
    Eigen::MatrixXd A = 1e-3 * Eigen::MatrixXd::Identity(p, p);
    std::vector<bool> taken(std::size_t(f.candidates()), false);
    for (Eigen::Index t = 0; t < state.range(0); ++t) {
      Eigen::Index best = -1;
      double best_v = 0;
      for (Eigen::Index i = 0; i < f.candidates(); ++i) {
        if (taken[std::size_t(i)]) continue;
        const Eigen::LLT<Eigen::MatrixXd> llt(A + f.block(i).transpose() * f.block(i));
        const double v = llt.matrixLLT().diagonal().array().log().sum();
        if (best < 0 || v > best_v) best = i, best_v = v;
      }
      taken[std::size_t(best)] = true;
      A += f.block(best).transpose() * f.block(best);
    }
    benchmark::DoNotOptimize(A.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_MaxDetNaive)
    ->ArgNames({"picks"})
    ->Args({5})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The same on grad features (p = 512) of the default network (7-256-128-64-7, k = 7
// output rows): 250 picks from 20 000, and lcmd on both feature maps. The naive greedy
// (a 512 × 512 factorization per candidate and pick) runs one pick over 1000 candidates;
// items are candidate evaluations (picks × candidates), so the times per item compare.
namespace {
const BlockFeatures& grad_features() {
  static const BlockFeatures f = [] {
    const DhChain robot = default_robot();
    Rng rng(2);
    const Eigen::MatrixXd Q = sample_configurations(robot, 20000, rng);
    Model m{Mlp<float>(MlpConfig{}, rng), Standardizer::fit(Q), {}};
    m.output.mean = Eigen::VectorXd::Zero(7);
    m.output.std = Eigen::VectorXd::Ones(7);
    return GradientSketch(m.net.config()).features(m, Q, 2);
  }();
  return f;
}

void run_grad(benchmark::State& state, DesignCriterion c, bool lazy = false) {
  const BlockFeatures& f = grad_features();
  run_greedy(state, f, c, lazy, f.candidates());
}

void run_lcmd(benchmark::State& state, const BlockFeatures& f) {
  BlockFeatures none;
  none.rows_per_candidate = f.rows_per_candidate;
  none.Phi.resize(0, f.dimension());
  for (auto _ : state) {
    Lcmd lcmd(f, none, int(state.range(1)));
    std::vector<std::uint8_t> taken(std::size_t(f.candidates()), 0);
    const auto picks = lcmd_picks(lcmd, taken, state.range(0));
    benchmark::DoNotOptimize(picks.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0) * f.candidates());
}
}  // namespace

static void BM_MaxDetGrad(benchmark::State& s) { run_grad(s, DesignCriterion::MaxDet); }
static void BM_BaitGrad(benchmark::State& s) { run_grad(s, DesignCriterion::Bait); }
static void BM_MaxDetGradLazy(benchmark::State& s) { run_grad(s, DesignCriterion::MaxDet, true); }
BENCHMARK(BM_MaxDetGradLazy)
    ->ArgNames({"picks", "threads"})
    ->Args({250, 1})
    ->Args({250, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
static void BM_LcmdGrad(benchmark::State& s) { run_lcmd(s, grad_features()); }
static void BM_LcmdJacobian(benchmark::State& s) { run_lcmd(s, pool_features()); }
BENCHMARK(BM_MaxDetGrad)
    ->ArgNames({"picks", "threads"})
    ->Args({250, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_BaitGrad)
    ->ArgNames({"picks", "threads"})
    ->Args({250, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_LcmdGrad)
    ->ArgNames({"picks", "threads"})
    ->Args({250, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_LcmdJacobian)
    ->ArgNames({"picks", "threads"})
    ->Args({250, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

static void BM_MaxDetGradNaive(benchmark::State& state) {
  const BlockFeatures& f = grad_features();
  const Eigen::Index p = f.dimension(), n = 1000;
  for (auto _ : state) {
    const Eigen::MatrixXd A = 1e-3 * Eigen::MatrixXd::Identity(p, p);
    Eigen::Index best = -1;
    double best_v = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::LLT<Eigen::MatrixXd> llt(A + f.block(i).transpose() * f.block(i));
      const double v = llt.matrixLLT().diagonal().array().log().sum();
      if (best < 0 || v > best_v) best = i, best_v = v;
    }
    benchmark::DoNotOptimize(best);
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_MaxDetGradNaive)->Unit(benchmark::kMillisecond)->UseRealTime();
