#include <benchmark/benchmark.h>

#include "alcal/nn/adam.hpp"
#include "alcal/nn/mc_dropout.hpp"
#include "alcal/nn/mlp.hpp"

using namespace alcal;

namespace {
Eigen::MatrixXf random_inputs(Eigen::Index rows, Eigen::Index cols, Rng& rng) {
  Eigen::MatrixXf X(rows, cols);
  for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = float(rng.uniform(-1.7, 1.7));
  return X;
}
}  // namespace

// One Adam step (forward with dropout, L1 loss, backward, update) on a mini-batch of
// size B of the thesis network 7-256-128-64-7. items = steps.
static void train_step(benchmark::State& state, int threads) {
  const Eigen::Index B = state.range(0);
  Rng rng(1);
  Mlp<float> net(MlpConfig{}, rng);
  Adam<float> adam(net.num_params());
  MlpWorkspace<float> ws(net, B);
  const Eigen::MatrixXf X = random_inputs(7, B, rng), T = random_inputs(7, B, rng);
  Mlp<float>::Vector grad(net.num_params());
  std::vector<std::uint64_t> ids(static_cast<std::size_t>(B));
  for (Eigen::Index i = 0; i < B; ++i) ids[std::size_t(i)] = std::uint64_t(i);
  std::uint64_t step = 0;
  for (auto _ : state) {
    const DropoutKey key{7, step++};
    net.train_step(X.data(), T.data(), B, LossKind::L1, &key, ids.data(), adam, 1e-7, grad.data(),
                   ws, threads);
  }
  state.SetItemsProcessed(state.iterations());
}
static void BM_TrainStep(benchmark::State& state) { train_step(state, 1); }
BENCHMARK(BM_TrainStep)->Arg(10)->Arg(25)->Arg(256);
// The same step with its gradient/update blocks shared by threads.
static void BM_TrainStepThreads(benchmark::State& state) { train_step(state, int(state.range(1))); }
BENCHMARK(BM_TrainStepThreads)
    ->ArgNames({"batch", "threads"})
    ->Args({10, 2})
    ->Args({256, 2})
    ->UseRealTime();

// Inference (no dropout) over N inputs, one thread. items = samples.
static void BM_Predict(benchmark::State& state) {
  const Eigen::Index N = state.range(0);
  Rng rng(1);
  Mlp<float> net(MlpConfig{}, rng);
  const Eigen::MatrixXf X = random_inputs(7, N, rng);
  Eigen::MatrixXf Y(7, N);
  MlpWorkspace<float> ws(net, 256);
  for (auto _ : state) {
    for (Eigen::Index c = 0; c < N; c += 256)
      net.predict(X.col(c).data(), std::min<Eigen::Index>(256, N - c), Y.col(c).data(), ws);
    benchmark::DoNotOptimize(Y.data());
  }
  state.SetItemsProcessed(state.iterations() * N);
}
BENCHMARK(BM_Predict)->Arg(20000);

// McD scoring: 25 dropout passes over N inputs -> per-sample uncertainty. items =
// samples; the counter GFLOPs is the effective rate (2 flops per weight per pass).
static void BM_McdScore(benchmark::State& state) {
  const Eigen::Index N = state.range(0);
  Rng rng(1);
  Mlp<float> net(MlpConfig{}, rng);
  const Eigen::MatrixXf X = random_inputs(7, N, rng);
  McDropoutOptions o{25, 11, static_cast<int>(state.range(1))};
  for (auto _ : state) {
    Eigen::VectorXf u = mc_dropout_uncertainty(net, X, o);
    benchmark::DoNotOptimize(u.data());
  }
  state.SetItemsProcessed(state.iterations() * N);
  const double flops = 2.0 * double(net.num_params()) * 25.0 * double(N);
  state.counters["GFLOPs"] =
      benchmark::Counter(flops * 1e-9 * double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_McdScore)
    ->ArgNames({"n", "threads"})
    ->Args({20000, 1})
    ->Args({20000, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The machine's practical float GEMM peak through Eigen (one thread): 1024^3.
static void BM_Sgemm(benchmark::State& state) {
  const Eigen::Index n = state.range(0);
  Rng rng(1);
  const Eigen::MatrixXf A = random_inputs(n, n, rng), B = random_inputs(n, n, rng);
  Eigen::MatrixXf C(n, n);
  for (auto _ : state) {
    C.noalias() = A * B;
    benchmark::DoNotOptimize(C.data());
  }
  state.counters["GFLOPs"] = benchmark::Counter(
      2.0 * double(n * n * n) * 1e-9 * double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Sgemm)->Arg(1024)->Unit(benchmark::kMillisecond);
