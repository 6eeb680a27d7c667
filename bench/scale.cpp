// Scale: selectors on pools of 10^6..10^7 configurations and DIRECT to 10^7 evaluations,
// with the process's peak resident memory (getrusage) next to the pool's own size, so
// that memory per pool point (the O(N) constant) can be read off. Each entry is meant to
// run in a process of its own (tools/scale-bench does that): the peak is per process.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <cmath>

#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/opt/direct.hpp"
#include "alcal/select/selector.hpp"

using namespace alcal;

namespace {
double peak_rss_mb() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

// Labels computed when asked: the harness holds no table of N poses.
class ForwardLabeler : public Labeler {
 public:
  explicit ForwardLabeler(const DhChain& robot) : robot_(robot) {}
  Vector7d label(Eigen::Index, const double* q) override { return pose_vector(robot_.forward(q)); }

 private:
  const DhChain& robot_;
};

void report_memory(benchmark::State& state, double before_mb, double pool_mb, Eigen::Index n) {
  const double peak = peak_rss_mb();
  state.counters["pool_MB"] = pool_mb;
  state.counters["peak_RSS_MB"] = peak;
  state.counters["start_RSS_MB"] = before_mb;
  state.counters["bytes_per_point"] = (peak - before_mb) * 1024.0 * 1024.0 / double(n);
}

void scale_select(benchmark::State& state, Method m) {
  const Eigen::Index n = state.range(0), k = state.range(1);
  const double before = peak_rss_mb();
  const DhChain robot = default_robot();
  Rng r(2);
  Model model{Mlp<float>(MlpConfig{}, r), Standardizer{}, Standardizer{}};
  Eigen::MatrixXd T;  // 100 labeled points: the model's standardizers, iGS's outputs
  {
    Rng rng(5);
    T = sample_configurations(robot, 100, rng);
    model.input = Standardizer::fit(T);
    model.output = Standardizer::fit(robot.forward_batch(T));
  }
  const Eigen::MatrixXd TY = robot.forward_batch(T);
  SelectorOptions o;
  o.method = m;
  o.threads = static_cast<int>(state.range(2));
  const double pool_mb = double(n) * double(robot.dof()) * sizeof(double) / (1024.0 * 1024.0);
  for (auto _ : state) {
    state.PauseTiming();
    Rng rng(1);
    Pool pool(sample_configurations(robot, n, rng));  // moved in: one copy of the pool
    ForwardLabeler labeler(robot);
    state.ResumeTiming();
    Rng pick(3);
    Selection s = select_from_pool(o, pool, {&T, &TY, &model, &labeler}, k, pick);
    benchmark::DoNotOptimize(s.indices.data());
  }
  state.SetItemsProcessed(state.iterations() * k);
  report_memory(state, before, pool_mb, n);
}

// A cheap 7-D objective, so that the time is DIRECT's bookkeeping.
double trivial(const Eigen::VectorXd& x) {
  return (x.array() - 0.3).square().sum() + 0.1 * std::sin(10 * x[0]);
}
}  // namespace

static void BM_ScaleGsx(benchmark::State& s) { scale_select(s, Method::Gsx); }
static void BM_ScaleIgs(benchmark::State& s) { scale_select(s, Method::Igs); }
static void BM_ScaleMcd(benchmark::State& s) { scale_select(s, Method::Mcd); }
BENCHMARK(BM_ScaleGsx)
    ->ArgNames({"pool", "k", "threads"})
    ->Args({1000000, 100, 2})
    ->Args({10000000, 100, 2})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
BENCHMARK(BM_ScaleIgs)
    ->ArgNames({"pool", "k", "threads"})
    ->Args({1000000, 100, 2})
    ->Args({10000000, 100, 2})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
BENCHMARK(BM_ScaleMcd)
    ->ArgNames({"pool", "k", "threads"})
    ->Args({100000, 100, 2})
    ->Args({1000000, 100, 2})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

// DIRECT to 10^5..10^7 evaluations: time per evaluation and peak memory (its rectangles).
// The process's CPU time is reported too (MeasureProcessCPUTime): on a shared machine the
// wall time per evaluation follows the load, the CPU time follows the code.
static void BM_ScaleDirect(benchmark::State& state) {
  const double before = peak_rss_mb();
  DirectOptions o;
  o.max_evaluations = state.range(0);
  long evals = 0;
  for (auto _ : state) {
    const DirectResult r =
        direct_minimize(trivial, Eigen::VectorXd::Zero(7), Eigen::VectorXd::Ones(7), o);
    evals += r.evaluations;
    benchmark::DoNotOptimize(r.f);
  }
  state.SetItemsProcessed(evals);
  state.counters["us_per_eval"] = benchmark::Counter(
      double(evals) * 1e-6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  report_memory(state, before, 0, evals);
}
BENCHMARK(BM_ScaleDirect)
    ->ArgNames({"evals"})
    ->Arg(100000)
    ->Arg(1000000)
    ->Arg(10000000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
