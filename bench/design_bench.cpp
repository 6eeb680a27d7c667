// Greedy design selectors on jacobian features (p = 32 for the iCub arm): 250 picks from a
// pool of 20 000, and the naive greedy that refactors A + Φ_iᵀΦ_i for every candidate at
// every pick, for the ratio (items = picks; compare the time per item).
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>

#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/select/greedy_design.hpp"
#include "alcal/select/jacobian_features.hpp"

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

void run_design(benchmark::State& state, DesignCriterion c) {
  const BlockFeatures& f = pool_features();
  const Eigen::MatrixXd W = f.Phi.topRows(6 * 2000).transpose() * f.Phi.topRows(6 * 2000) / 2000.0;
  GreedyDesignOptions o;
  o.criterion = c;
  o.threads = int(state.range(1));
  for (auto _ : state) {
    GreedyDesign design(o, f, Eigen::MatrixXd(0, f.dimension()), W);
    std::vector<std::uint8_t> taken(std::size_t(f.candidates()), 0);
    const auto picks = greedy_picks(design, taken, state.range(0));
    benchmark::DoNotOptimize(picks.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
}  // namespace

static void BM_MaxDetJacobian(benchmark::State& s) { run_design(s, DesignCriterion::MaxDet); }
static void BM_BaitJacobian(benchmark::State& s) { run_design(s, DesignCriterion::Bait); }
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
