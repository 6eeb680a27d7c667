#include "alcal/measure/flange_labels.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include "alcal/core/rng.hpp"
#include "alcal/core/units.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "six_axis_arm.hpp"

using namespace alcal;

namespace {

// A tracker away from the arm and point (or pose) targets at `offsets` on the tool.
SensorCell label_test_cell(TargetKind kind, const std::vector<Eigen::Vector3d>& offsets) {
  SensorCell cell;
  SensorStation st;
  st.base_from_sensor.t = Eigen::Vector3d(2800, 500, -300);
  st.base_from_sensor.R =
      Eigen::AngleAxisd(-1.1, Eigen::Vector3d(0.2, 0.3, 1).normalized()).toRotationMatrix();
  cell.stations.push_back(st);
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    Target t;
    t.id = int(i) + 4;
    t.kind = kind;
    t.offset.t = offsets[i];
    if (kind == TargetKind::Pose)
      t.offset.R = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()).toRotationMatrix();
    cell.targets.push_back(t);
  }
  return cell;
}

// Each configuration's true flange: the chain's, moved by a configuration-dependent error.
Pose true_flange(const SerialChain& chain, const Eigen::VectorXd& q) {
  const Pose f = chain.forward(q.data());
  const Eigen::Vector3d w(0.01 * std::sin(q[1]), -0.008, 0.006 * std::cos(q[2]));
  const Eigen::Matrix3d E = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  return {f.R * E, f.t + Eigen::Vector3d(0.3, -0.2 * std::cos(q[0]), 0.5)};
}

// The rows the cell's station sees of every target at every configuration of Q.
MeasurementSet label_test_rows(const SerialChain& chain, const SensorCell& cell,
                               const Eigen::MatrixXd& Q) {
  MeasurementSet m;
  m.kind = cell.targets.front().kind;
  m.source = "labels";
  const Pose sensor = cell.stations.front().base_from_sensor.inverse();
  const Eigen::Index T = Eigen::Index(cell.targets.size());
  m.Q.resize(Q.rows(), Q.cols() * T);
  m.Y.resize(m.kind == TargetKind::Pose ? 7 : 3, Q.cols() * T);
  for (Eigen::Index n = 0; n < Q.cols(); ++n)
    for (Eigen::Index t = 0; t < T; ++t) {
      const Target& target = cell.targets[std::size_t(t)];
      const Pose seen = sensor.compose(predicted_in_base(target, true_flange(chain, Q.col(n))));
      m.Q.col(n * T + t) = Q.col(n);
      if (m.kind == TargetKind::Pose)
        m.Y.col(n * T + t) = pose_vector(seen);
      else
        m.Y.col(n * T + t) = seen.t;
      m.target.push_back(target.id);
      m.config.push_back(int(n) + 100);
      m.station.push_back(0);
      m.line.push_back(0);
    }
  m.sigma_mm.setZero(m.size());
  m.sigma_deg.setZero(m.size());
  return m;
}

double rotation_between(const Eigen::Vector4d& a, const Eigen::Vector4d& b) {
  return Eigen::AngleAxisd(rotation_from_quaternion(a) * rotation_from_quaternion(b).transpose())
      .angle();
}

}  // namespace

TEST_CASE("three point targets give each configuration's whole flange pose") {
  const SerialChain chain = test::six_axis_origin_arm();
  Rng rng(1);
  const Eigen::MatrixXd Q = sample_configurations(chain, 12, rng);
  const SensorCell cell =
      label_test_cell(TargetKind::Point, {{80, 0, 30}, {-40, 70, 30}, {-40, -70, 30}});
  const FlangeLabels l = flange_labels(chain, cell, label_test_rows(chain, cell, Q));
  REQUIRE(l.Q.cols() == 12);
  CHECK(l.config.front() == 100);
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    const Vector7d truth = pose_vector(true_flange(chain, Q.col(n)));
    CHECK((l.Y.col(n).head<3>() - truth.head<3>()).norm() < 1e-9);
    CHECK(rotation_between(l.Y.col(n).tail<4>(), truth.tail<4>()) < 1e-11);
  }
}

TEST_CASE("one point target moves the flange, keeping the chain's rotation") {
  const SerialChain chain = test::six_axis_origin_arm();
  Rng rng(2);
  const Eigen::MatrixXd Q = sample_configurations(chain, 12, rng);
  const SensorCell cell = label_test_cell(TargetKind::Point, {{60, -20, 90}});
  const MeasurementSet m = label_test_rows(chain, cell, Q);
  const FlangeLabels l = flange_labels(chain, cell, m);
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    const Pose chain_flange = chain.forward(Q.col(n).data());
    // The rotation the one point cannot tell is left alone...
    CHECK(rotation_between(l.Y.col(n).tail<4>(), quaternion_from_rotation(chain_flange.R)) < 1e-8);
    // ...and the label explains the measured point exactly.
    const Pose label{rotation_from_quaternion(l.Y.col(n).tail<4>()), l.Y.col(n).head<3>()};
    const Eigen::Vector3d p = predicted_in_base(cell.targets.front(), label).t;
    CHECK((p - measured_in_base(cell, m, n).t).norm() < 1e-9);
  }
}

TEST_CASE("pose targets give the flange through their offsets; base targets give none") {
  const SerialChain chain = test::six_axis_origin_arm();
  Rng rng(3);
  const Eigen::MatrixXd Q = sample_configurations(chain, 8, rng);
  SensorCell cell = label_test_cell(TargetKind::Pose, {{30, 10, 50}, {-20, 40, 10}});
  const FlangeLabels l = flange_labels(chain, cell, label_test_rows(chain, cell, Q));
  for (Eigen::Index n = 0; n < Q.cols(); ++n) {
    const Vector7d truth = pose_vector(true_flange(chain, Q.col(n)));
    CHECK((l.Y.col(n).head<3>() - truth.head<3>()).norm() < 1e-9);
    CHECK(rotation_between(l.Y.col(n).tail<4>(), truth.tail<4>()) < 1e-11);
  }
  for (Target& t : cell.targets) t.link = TargetLink::Base;
  CHECK(flange_labels(chain, cell, label_test_rows(chain, cell, Q)).Q.cols() == 0);
}
