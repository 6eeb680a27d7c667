#include <benchmark/benchmark.h>

#include <cmath>

#include "../tests/opt/test_functions.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/opt/direct.hpp"
#include "alcal/opt/nlopt_direct.hpp"
#include "alcal/select/query_selector.hpp"

using namespace alcal;

namespace {
// A cheap 7-D objective, so the time is DIRECT's own bookkeeping. items = evaluations.
double trivial(const Eigen::VectorXd& x) {
  return (x.array() - 0.3).square().sum() + 0.1 * std::sin(10 * x[0]);
}

template <class Minimize>
void overhead(benchmark::State& state, Minimize minimize, DirectMode mode) {
  const int n = static_cast<int>(state.range(0));
  DirectOptions o;
  o.mode = mode;
  o.max_evaluations = state.range(1);
  long evals = 0;
  for (auto _ : state) {
    const DirectResult r = minimize(trivial, Eigen::VectorXd::Zero(n), Eigen::VectorXd::Ones(n), o);
    evals += r.evaluations;
    benchmark::DoNotOptimize(r.f);
  }
  state.SetItemsProcessed(evals);
  state.counters["us_per_eval"] = benchmark::Counter(
      double(evals) * 1e-6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
}  // namespace

static void BM_DirectOverhead(benchmark::State& s) {
  overhead(s, direct_minimize, DirectMode::Jones);
}
static void BM_DirectOverheadL(benchmark::State& s) {
  overhead(s, direct_minimize, DirectMode::LocallyBiased);
}
static void BM_NloptDirectOverhead(benchmark::State& s) {
  overhead(s, nlopt_direct_minimize, DirectMode::Jones);
}
static void BM_NloptDirectOverheadL(benchmark::State& s) {
  overhead(s, nlopt_direct_minimize, DirectMode::LocallyBiased);
}
BENCHMARK(BM_DirectOverhead)
    ->Args({7, 20000})
    ->Args({7, 100000})
    ->Args({7, 1000000})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_DirectOverheadL)
    ->Args({7, 20000})
    ->Args({7, 100000})
    ->Args({7, 1000000})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_NloptDirectOverhead)
    ->Args({7, 20000})
    ->Args({7, 100000})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_NloptDirectOverheadL)
    ->Args({7, 20000})
    ->Args({7, 100000})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// The suite to 1e-4 of the known minimum; the counter `evals` is the table's number.
static const int kSuiteRegistered = [] {
  for (const auto& t : suite::all())
    for (DirectMode mode : {DirectMode::Jones, DirectMode::LocallyBiased}) {
      const std::string name =
          "BM_DirectSuite/" + t.name + (mode == DirectMode::Jones ? "/jones" : "/l");
      benchmark::RegisterBenchmark(name.c_str(), [t, mode](benchmark::State& state) {
        DirectOptions o;
        o.mode = mode;
        o.max_evaluations = 0;
        o.max_iterations = 1000000;
        o.target_value = t.f_min + 1e-4 * std::fabs(t.f_min);
        long evals = 0;
        for (auto _ : state)
          evals =
              direct_minimize([&](const Eigen::VectorXd& x) { return t.f(x); }, t.lower, t.upper, o)
                  .evaluations;
        state.counters["evals"] = double(evals);
        state.SetItemsProcessed(state.iterations() * evals);
      });
    }
  return 0;
}();

// A query-synthesis batch: 250 GSx picks, 2000 DIRECT evaluations each. items = picks.
static void BM_QuerySelect(benchmark::State& state) {
  const DhChain robot = default_robot();
  Rng rng(1);
  const Eigen::MatrixXd TQ = sample_configurations(robot, 250, rng), TY = robot.forward_batch(TQ);
  QueryOptions o;
  o.method = Method::Gsx;
  for (auto _ : state) {
    Rng r(2);
    const Selection s = synthesize_queries(o, robot.lower(), robot.upper(),
                                           {&TQ, &TY, nullptr, nullptr}, state.range(0), r);
    benchmark::DoNotOptimize(s.Q.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_QuerySelect)
    ->Name("BM_QuerySelect/gsx")
    ->Arg(250)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
