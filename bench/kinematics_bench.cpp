#include <benchmark/benchmark.h>

#include "alcal/io/robot_file.hpp"
#include "alcal/io/urdf_robot.hpp"
#include "alcal/kinematics/sampling.hpp"

using namespace alcal;

namespace {

// One pose (FK + Shepperd quaternion) of `chain` per iteration, configurations cycled
// from a fixed set.
void time_single_poses(benchmark::State& state, const SerialChain& chain) {
  Rng rng(1);
  const Eigen::MatrixXd Q = sample_configurations(chain, 1024, rng);
  Eigen::Index i = 0;
  for (auto _ : state) {
    Vector7d p = pose_vector(chain.forward(Q.col(i).data()));
    benchmark::DoNotOptimize(p);
    i = (i + 1) & 1023;
  }
  state.SetItemsProcessed(state.iterations());
}

}  // namespace

// The iCub arm's DH table.
static void BM_ForwardKinematics(benchmark::State& state) {
  time_single_poses(state, default_robot());
}
BENCHMARK(BM_ForwardKinematics);

// The same arm as a general serial chain (origin links: each joint a fixed origin, then
// Rz; the torso folded in, the hand frame a tool link), as read from its URDF. Beside
// BM_ForwardKinematics: the ratio of the two is the cost of the general form.
static void BM_ForwardKinematicsOriginForm(benchmark::State& state) {
  time_single_poses(state, origin_form(default_robot()));
}
BENCHMARK(BM_ForwardKinematicsOriginForm);

// The Franka Panda from data/franka_panda.urdf (7 joints with rpy origins, tool link).
static void BM_ForwardKinematicsPandaUrdf(benchmark::State& state) {
  time_single_poses(state, load_urdf(std::string(ALCAL_DATA_DIR) + "/franka_panda.urdf",
                                     {"panda_link0", "panda_hand_tcp"})
                               .chain);
}
BENCHMARK(BM_ForwardKinematicsPandaUrdf);

// Batched FK over N configurations with T threads: items = poses.
static void BM_ForwardKinematicsBatch(benchmark::State& state) {
  const DhChain chain = default_robot();
  Rng rng(1);
  const Eigen::MatrixXd Q = sample_configurations(chain, state.range(0), rng);
  for (auto _ : state) {
    Eigen::MatrixXd Y = chain.forward_batch(Q, static_cast<int>(state.range(1)));
    benchmark::DoNotOptimize(Y.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_ForwardKinematicsBatch)
    ->ArgNames({"n", "threads"})
    ->Args({20000, 1})
    ->Args({20000, 2})
    ->UseRealTime();
