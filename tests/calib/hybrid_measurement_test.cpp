// The hybrid model kind trained from target rows instead of poses (flange_labels.hpp).
#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include "alcal/calib/metrics.hpp"
#include "alcal/calib/training.hpp"
#include "alcal/core/units.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/measure/flange_labels.hpp"
#include "six_axis_arm.hpp"

using namespace alcal;

namespace {

// The real flange: the chain's, turned by a smooth configuration-dependent rotation of
// about half a degree (what a DH table cannot hold, a correction network can).
Pose hybrid_test_flange(const SerialChain& chain, const double* q) {
  const Pose f = chain.forward(q);
  const Eigen::Vector3d w(0.008 * std::sin(q[1] + q[2]), 0.006 * std::cos(q[0]), 0.004);
  return {f.R * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix(), f.t};
}

MeasurementSet hybrid_test_rows(const SerialChain& chain, const SensorCell& cell,
                                const Eigen::MatrixXd& Q) {
  MeasurementSet m;
  m.kind = TargetKind::Point;
  m.source = "tracker";
  const Eigen::Index T = Eigen::Index(cell.targets.size());
  m.Q.resize(Q.rows(), Q.cols() * T);
  m.Y.resize(3, Q.cols() * T);
  for (Eigen::Index n = 0; n < Q.cols(); ++n)
    for (Eigen::Index t = 0; t < T; ++t) {
      const Target& target = cell.targets[std::size_t(t)];
      m.Q.col(n * T + t) = Q.col(n);
      m.Y.col(n * T + t) = predicted_in_base(target, hybrid_test_flange(chain, Q.col(n).data())).t;
      m.target.push_back(target.id);
      m.config.push_back(int(n));
      m.station.push_back(0);
      m.line.push_back(0);
    }
  m.sigma_mm.setZero(m.size());
  m.sigma_deg.setZero(m.size());
  return m;
}

SensorCell hybrid_test_cell(const std::vector<Eigen::Vector3d>& offsets) {
  SensorCell cell;
  cell.stations.push_back({});
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    Target t;
    t.id = int(i);
    t.offset.t = offsets[i];
    t.state = BlockState::Known;
    cell.targets.push_back(t);
  }
  cell.stations.front().state = BlockState::Known;
  return cell;
}

// The mean orientation error [deg] on test configurations of a hybrid trained on `cell`'s rows.
double orientation_error_after_training(const SensorCell& cell) {
  const SerialChain arm = test::six_axis_origin_arm(2.0);
  Rng rng(21);
  const Eigen::MatrixXd Q = sample_configurations(arm, 300, rng);
  const Eigen::MatrixXd Qtest = sample_configurations(arm, 200, rng);
  const FlangeLabels labels = flange_labels(arm, cell, hybrid_test_rows(arm, cell, Q));
  ModelTrainingOptions options;
  options.seed = 4;
  const TrainedModel h = train_model(labels.Q, labels.Y, options, nullptr, &arm);
  Eigen::MatrixXd truth(7, Qtest.cols());
  for (Eigen::Index n = 0; n < Qtest.cols(); ++n)
    truth.col(n) = pose_vector(hybrid_test_flange(arm, Qtest.col(n).data()));
  return pose_errors(h.model.predict_poses(Qtest), truth).geodesic_deg;
}

}  // namespace

TEST_CASE("a hybrid trained on three point targets learns an orientation error one target cannot") {
  const SerialChain arm = test::six_axis_origin_arm(2.0);
  Rng rng(22);
  const Eigen::MatrixXd Qtest = sample_configurations(arm, 200, rng);
  Eigen::MatrixXd truth(7, Qtest.cols());
  for (Eigen::Index n = 0; n < Qtest.cols(); ++n)
    truth.col(n) = pose_vector(hybrid_test_flange(arm, Qtest.col(n).data()));
  const double untrained = pose_errors(arm.forward_batch(Qtest), truth).geodesic_deg;
  REQUIRE(untrained > 0.3);
  const double three = orientation_error_after_training(
      hybrid_test_cell({{80, 0, 40}, {-40, 70, 40}, {-40, -70, 40}}));
  const double one = orientation_error_after_training(hybrid_test_cell({{0, 0, 120}}));
  CAPTURE(untrained);
  CAPTURE(three);
  CAPTURE(one);
  CHECK(three < 0.25 * untrained);
  // One point: the rotation about every line through it stays the chain's.
  CHECK(one > 0.8 * untrained);
}
