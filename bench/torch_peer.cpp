// LibTorch peers of the MLP benchmarks (-DALCAL_BENCH_TORCH=ON): the same network,
// loss, optimizer and sizes, one thread, so every ratio comes from one run.
#include <benchmark/benchmark.h>
#include <torch/torch.h>

namespace {
torch::nn::Sequential thesis_net() {
  return torch::nn::Sequential(torch::nn::Linear(7, 256), torch::nn::ReLU(),
                               torch::nn::Dropout(0.5), torch::nn::Linear(256, 128),
                               torch::nn::ReLU(), torch::nn::Dropout(0.5),
                               torch::nn::Linear(128, 64), torch::nn::ReLU(),
                               torch::nn::Dropout(0.5), torch::nn::Linear(64, 7));
}
}  // namespace

static void BM_Torch_TrainStep(benchmark::State& state) {
  torch::set_num_threads(1);
  torch::manual_seed(1);
  auto net = thesis_net();
  net->train();
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-7));
  const auto x = torch::randn({state.range(0), 7}), t = torch::randn({state.range(0), 7});
  for (auto _ : state) {
    adam.zero_grad();
    auto loss = torch::l1_loss(net->forward(x), t);
    loss.backward();
    adam.step();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Torch_TrainStep)->Arg(10)->Arg(25)->Arg(256);

static void BM_Torch_Predict(benchmark::State& state) {
  torch::set_num_threads(1);
  auto net = thesis_net();
  net->eval();
  torch::NoGradGuard no_grad;
  const auto x = torch::randn({state.range(0), 7});
  for (auto _ : state) benchmark::DoNotOptimize(net->forward(x).data_ptr());
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_Torch_Predict)->Arg(20000);

static void BM_Torch_McdScore(benchmark::State& state) {
  torch::set_num_threads(1);
  auto net = thesis_net();
  net->train();  // dropout on
  torch::NoGradGuard no_grad;
  const auto x = torch::randn({state.range(0), 7});
  for (auto _ : state) {
    std::vector<torch::Tensor> passes;
    for (int t = 0; t < 25; ++t) passes.push_back(net->forward(x));
    auto u = torch::stack(passes).std(0, /*unbiased=*/true).sum(1);
    benchmark::DoNotOptimize(u.data_ptr());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_Torch_McdScore)->Arg(20000)->Unit(benchmark::kMillisecond);
