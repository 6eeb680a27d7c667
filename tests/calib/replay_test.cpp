#include "alcal/calib/replay.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <set>

#include "alcal/core/error.hpp"
#include "alcal/core/units.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/measure/simulated_cell.hpp"
#include "six_axis_arm.hpp"

using namespace alcal;

namespace {

// The arm with every identified parameter moved a little (a true arm to calibrate).
SerialChain replay_test_truth(const SerialChain& nominal, Rng& rng) {
  const auto params = identified_parameters(nominal, {});
  Eigen::VectorXd step(Eigen::Index(params.size()));
  for (Eigen::Index c = 0; c < step.size(); ++c)
    step[c] = params[std::size_t(c)].kind >= kOriginRotationX || params[std::size_t(c)].kind == 3
                  ? rng.uniform(-2e-3, 2e-3)
                  : rng.uniform(-1, 1);
  return with_parameter_step(nominal, nominal, params, step, step);
}

// A tracker 3 m away watching two reflectors on the tool.
SensorCell replay_test_cell() {
  SensorCell cell;
  SensorStation st;
  st.base_from_sensor.t = Eigen::Vector3d(3000, -400, 600);
  st.base_from_sensor.R = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  cell.stations.push_back(st);
  for (int k = 0; k < 2; ++k) {
    Target t;
    t.id = k;
    t.offset.t = Eigen::Vector3d(k ? -40 : 50, k ? 60 : 0, 30);
    cell.targets.push_back(t);
  }
  return cell;
}

CalibrationConfig replay_config(Method method, std::vector<Eigen::Index> counts) {
  CalibrationConfig c;
  c.model.kind = ModelKind::Dh;
  c.selection.method = method;
  c.schedule.pose_counts = std::move(counts);
  c.schedule.seed = 5;
  return c;
}

}  // namespace

TEST_CASE("a replay splits the log by configuration, the same way for the same seed") {
  const SerialChain arm = test::six_axis_origin_arm();
  Rng rng(1);
  MeasurementSet m = simulate_measurements(arm, sample_configurations(arm, 40, rng),
                                           replay_test_cell(), MeasurementNoise{}, rng);
  // A lost row: configuration 7 has only one of its two targets.
  std::vector<Eigen::Index> rows;
  for (Eigen::Index r = 0; r < m.size(); ++r)
    if (!(m.config[std::size_t(r)] == 7 && m.target[std::size_t(r)] == 1)) rows.push_back(r);
  m = measurement_rows(m, rows);
  const ReplaySplit s = replay_split(m, 0.25, 9, 0);
  CHECK(s.test.size() == 10);
  CHECK(s.pool.size() == 30);
  std::set<int> all(s.test.begin(), s.test.end());
  all.insert(s.pool.begin(), s.pool.end());
  CHECK(all.size() == 40);
  const MeasurementSet test = measurement_configs(m, s.test);
  const MeasurementSet pool = measurement_configs(m, s.pool);
  CHECK(test.size() + pool.size() == m.size());
  const std::set<int> test_configs(test.config.begin(), test.config.end());
  for (int c : pool.config) CHECK(test_configs.count(c) == 0);
  CHECK(replay_split(m, 0.25, 9, 0).test == s.test);
  CHECK(replay_split(m, 0.25, 9, 1).test != s.test);  // the next repetition
  MeasurementSet one = measurement_configs(m, {3});
  CHECK_THROWS_AS(replay_split(one, 0.5, 1, 0), ConfigError);
}

TEST_CASE("a replay of a simulated log gives the errors of measuring the same poses live") {
  const SerialChain nominal = test::six_axis_origin_arm();
  Rng rng(2);
  const SerialChain truth = replay_test_truth(nominal, rng);
  const SensorCell cell = replay_test_cell();
  const Eigen::MatrixXd Q = sample_configurations(nominal, 60, rng);
  const MeasurementSet log = simulate_measurements(truth, Q, cell, MeasurementNoise{}, rng);
  SensorCell unknown = cell;
  for (auto& st : unknown.stations) st.state = BlockState::Unknown, st.base_from_sensor = {};
  for (auto& t : unknown.targets) t.state = BlockState::Unknown, t.offset = {};

  // Every pool configuration picked: the replay's last fit is the fit to the whole pool.
  const ReplaySplit split = replay_split(log, 0.5, 5, 0);
  ReplaySettings settings;
  const auto records =
      run_replay(replay_config(Method::Random, {10, Eigen::Index(split.pool.size())}), settings,
                 nominal, log, unknown);
  REQUIRE(records.size() == 2);
  const ReplayRecord& last = records.back();
  CHECK(last.poses == 30);
  CHECK(last.rows == 60);
  CHECK(last.test.n == 60);

  // Live: the true arm measured at the pool's configurations, the test's apart.
  auto columns = [&](const std::vector<int>& ids) {
    Eigen::MatrixXd out(Q.rows(), Eigen::Index(ids.size()));
    for (std::size_t i = 0; i < ids.size(); ++i) out.col(Eigen::Index(i)) = Q.col(ids[i]);
    return out;
  };
  Rng unused(0);
  const MeasurementSet live_pool =
      simulate_measurements(truth, columns(split.pool), cell, MeasurementNoise{}, unused);
  const MeasurementSet live_test =
      simulate_measurements(truth, columns(split.test), cell, MeasurementNoise{}, unused);
  const CellIdentificationResult live = identify_with_cell(nominal, live_pool, unknown);
  const TargetErrors e = target_errors(live.chain.forward_batch(live_test.Q), live_test, live.cell);
  const TargetErrorSummary expected = summarize_target_errors(e, live_test).back();
  CHECK(last.test.mean_mm == doctest::Approx(expected.mean_mm).epsilon(1e-9));
  CHECK(last.test.max_mm == doctest::Approx(expected.max_mm).epsilon(1e-9));
  // The nominal arm is millimetres off; the identified one fits the noise-free log.
  CHECK(expected.max_mm < 1e-6);
  CHECK(records.front().test.mean_mm < 1e-6);  // 10 poses already identify the arm here
}

TEST_CASE("a replay gives the same records for 1 and 2 threads, and auto names its regime") {
  const SerialChain nominal = test::six_axis_origin_arm();
  Rng rng(3);
  const SerialChain truth = replay_test_truth(nominal, rng);
  MeasurementNoise noise;
  noise.position_mm = 0.02;
  const MeasurementSet log = simulate_measurements(truth, sample_configurations(nominal, 120, rng),
                                                   replay_test_cell(), noise, rng);
  for (Method method : {Method::MaxDet, Method::Auto, Method::Gsx}) {
    CAPTURE(to_string(method));
    CalibrationConfig c = replay_config(method, {12, 24, 40});
    c.schedule.repetitions = 2;
    const auto one = run_replay(c, {}, nominal, log, {});
    c.threads = 2;
    const auto two = run_replay(c, {}, nominal, log, {});
    REQUIRE(one.size() == 6);
    REQUIRE(two.size() == 6);
    for (std::size_t i = 0; i < one.size(); ++i) {
      CHECK(one[i].test.mean_mm == two[i].test.mean_mm);
      CHECK(one[i].design_regime == two[i].design_regime);
    }
    if (method == Method::Auto) {
      CHECK(one[0].design_regime == "prior");  // nothing measured before the first batch
      // A geometric arm measured with the noise the design assumes: the parametric regime.
      CHECK(one[1].design_regime == "parametric");
    }
  }
}

TEST_CASE("a replay refuses what it cannot run, naming the setting") {
  const SerialChain nominal = test::six_axis_origin_arm();
  Rng rng(4);
  const MeasurementSet log = simulate_measurements(nominal, sample_configurations(nominal, 20, rng),
                                                   replay_test_cell(), MeasurementNoise{}, rng);
  auto field_of = [&](const CalibrationConfig& c, const ReplaySettings& s) {
    try {
      run_replay(c, s, nominal, log, {});
    } catch (const FieldError& e) {
      return e.field();
    }
    return std::string("none");
  };
  CHECK(field_of(replay_config(Method::Mcd, {5}), {}) == "selection.method");
  CHECK(field_of(replay_config(Method::Igs, {5}), {}) == "selection.method");
  CalibrationConfig mlp = replay_config(Method::Random, {5});
  mlp.model.kind = ModelKind::Mlp;
  CHECK(field_of(mlp, {}) == "model.kind");
  CalibrationConfig stopped = replay_config(Method::Random, {5});
  stopped.stopping.max_poses = 3;
  CHECK(field_of(stopped, {}) == "stopping.max_poses");
  CalibrationConfig query = replay_config(Method::Random, {5});
  query.selection.mode = SelectionMode::Query;
  CHECK(field_of(query, {}) == "selection.mode");
  CHECK(field_of(replay_config(Method::Random, {5, 11}), {}) == "schedule.pose_counts");
  ReplaySettings bad;
  bad.test_fraction = 1;
  CHECK(field_of(replay_config(Method::Random, {5}), bad) == "replay.test_fraction");
}

TEST_CASE(
    "a simulated cell: the loop measures live, identifies through it, the same for 2 threads") {
  const SerialChain nominal = test::six_axis_origin_arm();
  Rng rng(7);
  const SerialChain truth = replay_test_truth(nominal, rng);
  CalibrationConfig c = replay_config(Method::MaxDet, {15, 30});
  c.selection.pool_size = 400;
  c.schedule.test_size = 100;
  SensorNoise exact;  // noise-free: the identified arm must fit the true targets
  const auto records = run_simulated_cell(c, {}, nominal, truth, replay_test_cell(), exact);
  REQUIRE(records.size() == 2);
  CHECK(records[1].poses == 30);
  CHECK(records[1].rows == 60);
  CHECK(records[1].test.n == 200);  // 100 test configurations × 2 reflectors
  CHECK(records[1].test.max_mm < 1e-6);
  // A tracker's noise, lost rows and gross errors: rows go missing, gross ones are rejected.
  SensorNoise tracker;
  tracker.along_mm = 0.01;
  tracker.across_mm_per_m = 0.005;
  tracker.lost_fraction = 0.05;
  tracker.gross_fraction = 0.02;
  tracker.gross_mm = 3;
  c.schedule.pose_counts = {40, 80};
  const auto one = run_simulated_cell(c, {}, nominal, truth, replay_test_cell(), tracker);
  c.threads = 2;
  const auto two = run_simulated_cell(c, {}, nominal, truth, replay_test_cell(), tracker);
  REQUIRE(one.size() == 2);
  CHECK(one[1].rows < 160);
  CHECK(one[1].rejected > 0);
  CHECK(one[1].test.mean_mm < 0.05);
  for (std::size_t i = 0; i < one.size(); ++i) CHECK(one[i].test.mean_mm == two[i].test.mean_mm);
}
