#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "alcal/core/isa.hpp"
#include "alcal/nn/adam.hpp"
#include "alcal/nn/mc_dropout.hpp"
#include "alcal/nn/micro_kernel.hpp"
#include "alcal/nn/mlp.hpp"

using namespace alcal;

namespace {
Eigen::MatrixXf random_inputs(Eigen::Index rows, Eigen::Index cols, Rng& rng) {
  Eigen::MatrixXf X(rows, cols);
  for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = float(rng.uniform(-1.7, 1.7));
  return X;
}

// FMA chains kept in registers: enough independent ones to cover the FMA latency on
// every port. Returns the flops done (2 per lane per FMA). One function per instruction
// set, the one core/isa.hpp's active variant names (ALCAL_ISA forces it).
constexpr int kChains = 16;
#if defined(__x86_64__)
__attribute__((target("avx512f"))) double fma_loop_avx512(long reps) {
  const __m512 x = _mm512_set1_ps(0.999999f), y = _mm512_set1_ps(1e-7f);
  __m512 acc[kChains];
  for (int c = 0; c < kChains; ++c) acc[c] = _mm512_set1_ps(float(c));
  for (long r = 0; r < reps; ++r)
    for (int c = 0; c < kChains; ++c) acc[c] = _mm512_fmadd_ps(acc[c], x, y);
  __m512 sum = acc[0];
  for (int c = 1; c < kChains; ++c) sum = _mm512_add_ps(sum, acc[c]);
  benchmark::DoNotOptimize(sum);
  return 2.0 * 16 * kChains * double(reps);
}
__attribute__((target("avx2,fma"))) double fma_loop_avx2(long reps) {
  const __m256 x = _mm256_set1_ps(0.999999f), y = _mm256_set1_ps(1e-7f);
  __m256 acc[kChains];
  for (int c = 0; c < kChains; ++c) acc[c] = _mm256_set1_ps(float(c));
  for (long r = 0; r < reps; ++r)
    for (int c = 0; c < kChains; ++c) acc[c] = _mm256_fmadd_ps(acc[c], x, y);
  __m256 sum = acc[0];
  for (int c = 1; c < kChains; ++c) sum = _mm256_add_ps(sum, acc[c]);
  benchmark::DoNotOptimize(sum);
  return 2.0 * 8 * kChains * double(reps);
}
#endif
// Generic: scalar multiply-add chains (the compiler may vectorize them).
double fma_loop_generic(long reps) {
  float acc[kChains];
  for (int c = 0; c < kChains; ++c) acc[c] = float(c);
  for (long r = 0; r < reps; ++r) {
    for (int c = 0; c < kChains; ++c) acc[c] = acc[c] * 0.999999f + 1e-7f;
    benchmark::ClobberMemory();
  }
  benchmark::DoNotOptimize(acc);
  return 2.0 * kChains * double(reps);
}
double fma_loop(long reps) {
#if defined(__x86_64__)
  if (active_isa() == Isa::Avx512) return fma_loop_avx512(reps);
  if (active_isa() == Isa::Avx2) return fma_loop_avx2(reps);
#endif
  return fma_loop_generic(reps);
}

// The kernels' variant in every result file's context (google benchmark's JSON header).
const bool kIsaInContext = [] {
  benchmark::AddCustomContext("alcal_isa", std::string(isa_name(active_isa())));
  return true;
}();

// This core's FP32 FMA peak in GFLOP/s, measured once per process (best of five 20 ms
// runs): the floor of the FLOP phases below.
double fma_peak_gflops() {
  static const double peak = [] {
    double best = 0;
    for (int i = 0; i < 5; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      const double flops = fma_loop(1 << 20);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      best = std::max(best, flops / s * 1e-9);
    }
    return best;
  }();
  return peak;
}

// Adam's memory traffic per parameter: reads θ, g, m, v and writes θ, m, v (7 floats).
constexpr double kAdamBytesPerParam = 7 * sizeof(float);

// The same traffic as an Adam update over n parameters with one add per array: the
// bandwidth that bounds Adam from below at this footprint.
void adam_traffic(float* p, const float* g, float* m, float* v, Eigen::Index n) {
  for (Eigen::Index i = 0; i < n; ++i) {
    p[i] = p[i] + g[i];
    m[i] = m[i] + g[i];
    v[i] = v[i] + g[i];
  }
}

// GB/s of adam_traffic over n parameters, measured once per n (best of five).
double adam_bandwidth_gbps(Eigen::Index n) {
  static std::vector<std::pair<Eigen::Index, double>> known;
  for (const auto& [size, gbps] : known)
    if (size == n) return gbps;
  std::vector<float> p(std::size_t(n), 1.0f), g(std::size_t(n), 0.0f), m(std::size_t(n), 0.0f),
      v(std::size_t(n), 0.0f);
  double best = 0;
  for (int i = 0; i < 5; ++i) {
    const int reps = 200;
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < reps; ++r) {
      adam_traffic(p.data(), g.data(), m.data(), v.data(), n);
      benchmark::ClobberMemory();
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::max(best, kAdamBytesPerParam * double(n) * reps / s * 1e-9);
  }
  known.emplace_back(n, best);
  return best;
}

// Multiply-adds of one forward pass of a batch of B: the sum over layers of rows × cols.
double weight_count(const Mlp<float>& net) {
  double w = 0;
  for (int l = 0; l < net.num_layers(); ++l)
    w += double(net.config().sizes[l]) * double(net.config().sizes[l + 1]);
  return w;
}
// The train step's FLOPs at batch B: forward, deltas (every layer but the first) and
// weight gradients, 2 per multiply-add.
struct StepFlops {
  double forward, deltas, gradients;
  double total() const { return forward + deltas + gradients; }
};
StepFlops step_flops(const Mlp<float>& net, Eigen::Index B) {
  const double w = weight_count(net), first = double(net.config().sizes[0] * net.config().sizes[1]);
  return {2 * w * double(B), 2 * (w - first) * double(B), 2 * w * double(B)};
}
}  // namespace

// The core's FP32 FMA peak: a register-resident FMA loop at the widest vector of the
// active variant (AVX-512, AVX2+FMA, or scalar for generic). Compare BM_Sgemm and the kernels'
// GFLOPs.
static void BM_FmaPeak(benchmark::State& state) {
  double flops = 0;
  for (auto _ : state) flops += fma_loop(1 << 16);
  state.counters["GFLOPs"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FmaPeak);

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
  // Effective rate (the matrix products' FLOPs; Adam's ~10 per parameter not counted).
  state.counters["GFLOPs"] = benchmark::Counter(
      step_flops(net, B).total() * 1e-9 * double(state.iterations()), benchmark::Counter::kIsRate);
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

// The train step by phase, one thread: each phase timed on its own (forward with
// dropout, loss and dL/dY; deltas; weight gradients; Adam over all parameters). Counters
// per phase: its mean time (*_us), its share of the step (*_share) and its floor
// (*_floor_us: FLOPs at the measured FMA peak; Adam: its bytes at the bandwidth of the
// same traffic, adam_traffic). floor_us sums the floors: the step's distance from them.
static void BM_TrainPhases(benchmark::State& state) {
  const Eigen::Index B = state.range(0);
  Rng rng(1);
  Mlp<float> net(MlpConfig{}, rng);
  Adam<float> adam(net.num_params());
  MlpWorkspace<float> ws(net, B);
  const Eigen::MatrixXf X = random_inputs(7, B, rng), T = random_inputs(7, B, rng);
  Mlp<float>::Vector grad(net.num_params());
  std::vector<std::uint64_t> ids(static_cast<std::size_t>(B));
  for (Eigen::Index i = 0; i < B; ++i) ids[std::size_t(i)] = std::uint64_t(i);
  const double peak = fma_peak_gflops() * 1e9;
  const double bandwidth = adam_bandwidth_gbps(net.num_params()) * 1e9;
  double t[4] = {0, 0, 0, 0};
  std::uint64_t step = 0;
  using Clock = std::chrono::steady_clock;
  for (auto _ : state) {
    const DropoutKey key{7, step++};
    const auto t0 = Clock::now();
    benchmark::DoNotOptimize(
        net.forward_loss(X.data(), T.data(), B, LossKind::L1, &key, ids.data(), ws));
    const auto t1 = Clock::now();
    net.backward_deltas(B, ws);
    const auto t2 = Clock::now();
    net.weight_gradients(X.data(), B, grad.data(), ws);
    const auto t3 = Clock::now();
    adam.step(net.params().data(), grad.data(), 1e-7);
    const auto t4 = Clock::now();
    t[0] += std::chrono::duration<double>(t1 - t0).count();
    t[1] += std::chrono::duration<double>(t2 - t1).count();
    t[2] += std::chrono::duration<double>(t3 - t2).count();
    t[3] += std::chrono::duration<double>(t4 - t3).count();
  }
  const double iters = double(state.iterations()), total = t[0] + t[1] + t[2] + t[3];
  const StepFlops f = step_flops(net, B);
  const double floors[4] = {f.forward / peak, f.deltas / peak, f.gradients / peak,
                            kAdamBytesPerParam * double(net.num_params()) / bandwidth};
  const char* names[4] = {"fwd", "delta", "grad", "adam"};
  double floor_sum = 0;
  for (int i = 0; i < 4; ++i) {
    state.counters[std::string(names[i]) + "_us"] = t[i] / iters * 1e6;
    state.counters[std::string(names[i]) + "_share"] = t[i] / total;
    state.counters[std::string(names[i]) + "_floor_us"] = floors[i] * 1e6;
    floor_sum += floors[i];
  }
  state.counters["floor_us"] = floor_sum * 1e6;
  state.counters["peak_GFLOPs"] = peak * 1e-9;
  state.counters["adam_GBps"] = bandwidth * 1e-9;
}
BENCHMARK(BM_TrainPhases)->Arg(10)->Arg(256);

// Adam over the network's parameters alone. Counters: its bytes per second, and its
// floor: the same bytes at adam_traffic's bandwidth (floor_us; floor_GBps).
static void BM_AdamStep(benchmark::State& state) {
  Rng rng(1);
  Mlp<float> net(MlpConfig{}, rng);
  Adam<float> adam(net.num_params());
  Mlp<float>::Vector grad = Mlp<float>::Vector::Constant(net.num_params(), 1e-3f);
  for (auto _ : state) {
    adam.step(net.params().data(), grad.data(), 1e-7);
    benchmark::ClobberMemory();
  }
  const double bytes = kAdamBytesPerParam * double(net.num_params());
  state.counters["GBps"] =
      benchmark::Counter(bytes * 1e-9 * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["bytes"] = bytes;
  state.counters["floor_GBps"] = adam_bandwidth_gbps(net.num_params());
  state.counters["floor_us"] = bytes / (adam_bandwidth_gbps(net.num_params()) * 1e9) * 1e6;
}
BENCHMARK(BM_AdamStep);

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
  const double flops = 2.0 * weight_count(net) * 25.0 * double(N);
  state.counters["GFLOPs"] =
      benchmark::Counter(flops * 1e-9 * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["flop"] = flops;  // per iteration: GFLOP/s by CPU time in tools/bench-nn-csv
  // Share of the FMA peak (one thread's peak times the threads).
  state.counters["of_peak"] = benchmark::Counter(
      flops * 1e-9 * double(state.iterations()) / (fma_peak_gflops() * double(state.range(1))),
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_McdScore)
    ->ArgNames({"n", "threads"})
    ->Args({20000, 1})
    ->Args({20000, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// One layer's product Z (m × n) = W (m × k) · A (k × n) at the network's shapes, side by
// side: impl 0 Eigen's product (what Mlp uses with the generic variant), 1 kernel_gemm, 2
// kernel_gemm with bias, ReLU, dropout and the derivative fused into its store (the
// forward pass of a hidden layer in training). GFLOPs counts the product only.
static void BM_LayerProduct(benchmark::State& state) {
  const Eigen::Index m = state.range(0), k = state.range(1), n = state.range(2);
  const int impl = int(state.range(3));
  Rng rng(1);
  const Eigen::MatrixXf W = random_inputs(m, k, rng), A = random_inputs(k, n, rng);
  const Eigen::VectorXf b = random_inputs(m, 1, rng);
  Eigen::MatrixXf Z(m, n), D(m, n);
  std::vector<std::uint64_t> hash(static_cast<std::size_t>(n));
  for (auto& h : hash) h = rng.next();
  KernelEpilogue e;
  if (impl == 2) {
    e.bias = b.data();
    e.relu = true;
    e.column_hash = hash.data();
    e.threshold = 0x80000000u;
    e.keep_scale = 2.0f;
    e.deriv = D.data();
  }
  for (auto _ : state) {
    if (impl == 0)
      Z.noalias() = W * A;
    else
      kernel_gemm(int(m), int(n), int(k), W.data(), m, A.data(), 1, k, Z.data(), m, e);
    benchmark::DoNotOptimize(Z.data());
  }
  state.counters["GFLOPs"] = benchmark::Counter(
      2.0 * double(m * n * k) * 1e-9 * double(state.iterations()), benchmark::Counter::kIsRate);
}
static void layer_shapes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"m", "k", "n", "impl"});
  for (long n : {10, 256})
    for (const auto& mk : {std::pair{256L, 7L}, {128L, 256L}, {64L, 128L}, {7L, 64L}})
      for (long impl : {0, 1, 2}) b->Args({mk.first, mk.second, n, impl});
}
BENCHMARK(BM_LayerProduct)->Apply(layer_shapes);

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
