#include <benchmark/benchmark.h>

#include <limits>

#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/select/selector.hpp"

using namespace alcal;

namespace {
struct Fixture {
  DhChain robot = default_robot();
  Eigen::MatrixXd pool, labels;
  Model model;
  explicit Fixture(Eigen::Index n)
      : model{[] {
                Rng r(2);
                return Mlp<float>(MlpConfig{}, r);
              }(),
              Standardizer{}, Standardizer{}} {
    Rng rng(1);
    pool = sample_configurations(robot, n, rng);
    labels = robot.forward_batch(pool);
    model.input = Standardizer::fit(pool);
    model.output = Standardizer::fit(labels);
  }
};

void run_select(benchmark::State& state, Method m) {
  const Eigen::Index n = state.range(0), k = state.range(1);
  Fixture f(n);
  SelectorOptions o;
  o.method = m;
  o.threads = static_cast<int>(state.range(2));
  for (auto _ : state) {
    Pool pool(f.pool);
    TableLabeler labeler(f.labels);
    Rng rng(3);
    Selection s = select_from_pool(o, pool, {nullptr, nullptr, &f.model, &labeler}, k, rng);
    benchmark::DoNotOptimize(s.indices.data());
  }
  state.SetItemsProcessed(state.iterations() * k);  // picks
}
}  // namespace

static void BM_GsxSelect(benchmark::State& s) { run_select(s, Method::Gsx); }
static void BM_IgsSelect(benchmark::State& s) { run_select(s, Method::Igs); }
static void BM_McdSelect(benchmark::State& s) { run_select(s, Method::Mcd); }
BENCHMARK(BM_GsxSelect)
    ->ArgNames({"pool", "k", "threads"})
    ->Args({20000, 1000, 1})
    ->Args({20000, 1000, 2})
    ->Args({1000000, 1000, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_IgsSelect)
    ->ArgNames({"pool", "k", "threads"})
    ->Args({20000, 1000, 1})
    ->Args({20000, 1000, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_McdSelect)
    ->ArgNames({"pool", "k", "threads"})
    ->Args({20000, 1000, 1})
    ->Args({20000, 1000, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The naive GSx: every pick recomputes every pool point's distance to all of T ∪ B
// (what an implementation without the incremental minimum does). items = picks.
static void BM_GsxNaive(benchmark::State& state) {
  const Eigen::Index n = state.range(0), k = state.range(1);
  Fixture f(n);
  for (auto _ : state) {
    std::vector<bool> taken(static_cast<std::size_t>(n), false);
    std::vector<Eigen::Index> picks{0};
    taken[0] = true;
    while (Eigen::Index(picks.size()) < k) {
      double best = -1;
      Eigen::Index arg = -1;
      for (Eigen::Index c = 0; c < n; ++c) {
        if (taken[std::size_t(c)]) continue;
        double m = std::numeric_limits<double>::infinity();
        for (Eigen::Index p : picks) m = std::min(m, (f.pool.col(c) - f.pool.col(p)).squaredNorm());
        if (m > best) best = m, arg = c;
      }
      taken[std::size_t(arg)] = true;
      picks.push_back(arg);
    }
    benchmark::DoNotOptimize(picks.data());
  }
  state.SetItemsProcessed(state.iterations() * k);
}
BENCHMARK(BM_GsxNaive)
    ->ArgNames({"pool", "k"})
    ->Args({20000, 1000})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
