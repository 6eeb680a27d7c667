// Inference on a robot's controller must not touch the heap once set up: the network's
// predict, a model's single and batched pose predictions (plain and hybrid), and DH
// forward kinematics. The allocation counter sees malloc and so operator new as well.
#include <doctest/doctest.h>

#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/model/model.hpp"
#include "allocation_counter.hpp"

using namespace alcal;
using alcal::test::allocations_so_far;

namespace {
Model plain_model(const DhChain& robot, const Eigen::MatrixXd& Q, Rng& rng) {
  return Model{Mlp<float>(MlpConfig{}, rng), Standardizer::fit(Q),
               Standardizer::fit(robot.forward_batch(Q))};
}

// A hybrid model whose correction network has initial (not zero) weights.
Model hybrid(const DhChain& robot, const Eigen::MatrixXd& Q, Rng& rng) {
  Model m = hybrid_model(MlpConfig{{7, 64, 32, 7}}, Q, robot, rng);
  m.net.params() = Mlp<float>(m.net.config(), rng).params();  // initial weights, not zero
  m.output = correction_standardizer(Eigen::MatrixXd::Random(7, 20) * 0.01);
  return m;
}
}  // namespace

TEST_CASE("the allocation counter counts malloc and operator new") {
  const long before = allocations_so_far();
  Eigen::MatrixXf tmp = Eigen::MatrixXf::Random(7, 64) * 2.0f;  // Eigen's malloc
  const long after_eigen = allocations_so_far();
  CHECK(after_eigen > before);
  auto* p = new std::vector<int>(100);  // operator new, twice
  CHECK(allocations_so_far() >= after_eigen + 2);
  delete p;
  CHECK(tmp.size() == 7 * 64);
}

TEST_CASE("Mlp::predict allocates nothing once its workspace is set up") {
  Rng rng(2);
  const Mlp<float> net(MlpConfig{}, rng);
  MlpWorkspace<float> ws(net, 64);
  Eigen::MatrixXf X = Eigen::MatrixXf::Random(7, 64), Y(7, 64);
  float in[7] = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f, 0.7f}, out[7];
  net.predict(X.data(), 64, Y.data(), ws);  // warm-up
  const long before = allocations_so_far();
  for (int i = 0; i < 10; ++i) {
    net.predict(in, 1, out, ws);
    net.predict(X.data(), 64, Y.data(), ws);
  }
  CHECK(allocations_so_far() == before);
}

TEST_CASE("pose predictions of plain and hybrid models allocate nothing once set up") {
  const DhChain robot = default_robot();
  Rng rng(3);
  const Eigen::MatrixXd Q = sample_configurations(robot, 256, rng);
  for (const bool is_hybrid : {false, true}) {
    CAPTURE(is_hybrid);
    const Model m = is_hybrid ? hybrid(robot, Q, rng) : plain_model(robot, Q, rng);
    const Eigen::MatrixXd expected = m.predict_poses(Q);
    PoseWorkspace ws(m, Q.cols());
    Eigen::MatrixXd P(7, Q.cols());
    Eigen::MatrixXd singles(7, Q.cols());
    const long before = allocations_so_far();
    m.predict_poses(Q.data(), Q.cols(), P.data(), ws);
    for (Eigen::Index c = 0; c < Q.cols(); ++c)
      m.predict_pose(Q.col(c).data(), singles.col(c).data(), ws);
    CHECK(allocations_so_far() == before);
    // One configuration goes through Eigen's matrix-vector product, a batch through its
    // matrix-matrix product: the float sums round differently, within float precision.
    CHECK((singles - P).topRows(3).cwiseAbs().maxCoeff() < 1e-3);
    CHECK((singles - P).bottomRows(4).cwiseAbs().maxCoeff() < 1e-6);
    CHECK(P == expected);
    if (!is_hybrid) {  // the batch path of the network, in Eigen's array form
      Eigen::MatrixXd raw =
          m.output.invert(m.predict_standardized(m.standardize_inputs(Q)).cast<double>());
      for (Eigen::Index c = 0; c < raw.cols(); ++c) normalize_pose_quaternion(raw.col(c).data());
      CHECK(raw == P);
    }
  }
}

TEST_CASE("DH forward kinematics allocates nothing once set up") {
  const DhChain robot = default_robot();
  Rng rng(4);
  const Eigen::MatrixXd Q = sample_configurations(robot, 100, rng);
  FkWorkspace ws(robot);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  const long before = allocations_so_far();
  for (Eigen::Index c = 0; c < Q.cols(); ++c) {
    const Pose p = robot.forward(Q.col(c).data());
    robot.forward_frames(Q.col(c).data(), ws);
    sum += p.t - ws.frames.back().t;
    sum += pose_vector(p).head<3>();
  }
  CHECK(allocations_so_far() == before);
  CHECK(sum.allFinite());
}
