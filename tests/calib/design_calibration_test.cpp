// maxdet and bait in the calibration loop: DH identification on the geometric scenario.
#include <doctest/doctest.h>

#include "alcal/calib/calibration.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/scenario_file.hpp"
#include "test_support.hpp"

using namespace alcal;

namespace {
CalibrationConfig dh_config(Method method, const Scenario& s) {
  CalibrationConfig c;
  c.preset = preset_by_name("default");
  c.model.kind = ModelKind::Dh;
  c.selection.method = method;
  c.schedule.pose_counts = {20, 40, 60};
  c.selection.pool_size = 2000;
  c.schedule.test_size = 300;
  c.noise = s.noise;
  c.schedule.seed = 3;
  return c;
}
}  // namespace

TEST_CASE(
    "design selectors identify the geometric robot better than Random, as the linearization "
    "predicts") {
  const Scenario s = load_scenario(test::data_path("scenarios/geometric.toml"));
  const TrueRobot truth = s.true_robot();
  double random_error = 0, random_predicted = 0;
  {
    auto c = dh_config(Method::Random, s);
    c.schedule.repetitions = 2;
    const auto recs = run_calibration(c, s.nominal, truth);
    for (const auto& r : recs)
      if (r.iteration == 3)
        random_error += r.errors.position_mm / 2, random_predicted += r.predicted_mm / 2;
  }
  for (Method m : {Method::MaxDet, Method::Bait}) {
    CAPTURE(to_string(m));
    auto c = dh_config(m, s);
    c.schedule.repetitions = 2;
    const auto recs = run_calibration(c, s.nominal, truth);
    double error = 0, predicted = 0;
    for (const auto& r : recs)
      if (r.iteration == 3) error += r.errors.position_mm / 2, predicted += r.predicted_mm / 2;
    CAPTURE(error);
    CAPTURE(predicted);
    CAPTURE(random_error);
    CAPTURE(random_predicted);
    // The prediction of the design is better than Random's by far more than its noise,
    // and the measured error follows it (two repetitions of 300 test poses: ±25 %).
    CHECK(predicted < 0.85 * random_predicted);
    CHECK(error == doctest::Approx(predicted).epsilon(0.25));
    CHECK(error < random_error);
  }
}

TEST_CASE(
    "design selectors in calibration do not depend on the thread count, in pool and query mode") {
  const Scenario s = load_scenario(test::data_path("scenarios/geometric.toml"));
  for (bool query : {false, true}) {
    auto a = dh_config(Method::Bait, s), b = a;
    a.selection.mode = b.selection.mode = query ? SelectionMode::Query : SelectionMode::Pool;
    a.selection.query.evaluations = b.selection.query.evaluations = 200;
    a.schedule.pose_counts = b.schedule.pose_counts = {10, 20};
    b.threads = 2;
    const auto ra = run_calibration(a, s.nominal, s.true_robot()),
               rb = run_calibration(b, s.nominal, s.true_robot());
    REQUIRE(ra.size() == rb.size());
    for (std::size_t i = 0; i < ra.size(); ++i) {
      CHECK(ra[i].errors.position_mm == rb[i].errors.position_mm);
      if (ra[i].iteration > 0)
        CHECK(ra[i].predicted_mm == rb[i].predicted_mm);  // none before measuring
    }
  }
}

TEST_CASE("design selector settings that cannot work are named") {
  const Scenario s = load_scenario(test::data_path("scenarios/geometric.toml"));
  auto c = dh_config(Method::MaxDet, s);
  c.model.kind = ModelKind::Mlp;
  c.selection.design.features = FeatureMap::Jacobian;
  CHECK_THROWS_WITH_AS(
      run_calibration(c, s.nominal, s.true_robot()),
      "selection.design.features = jacobian; model kind mlp has no DH model to linearize: "
      "use grad or last (or model kind dh or hybrid)",
      ConfigError);
  c.selection.design.features = FeatureMap::Combined;
  CHECK_THROWS_WITH_AS(run_calibration(c, s.nominal, s.true_robot()),
                       doctest::Contains("selection.design.features = combined; model kind mlp"),
                       ConfigError);
  c = dh_config(Method::Lcmd, s);
  c.selection.design.features = FeatureMap::Grad;
  CHECK_THROWS_WITH_AS(
      run_calibration(c, s.nominal, s.true_robot()),
      "selection.design.features = grad; model kind dh has no network: use jacobian (or "
      "model kind mlp or hybrid)",
      ConfigError);
  c = dh_config(Method::Gsx, s);
  c.selection.design.features = FeatureMap::Jacobian;
  CHECK_THROWS_WITH_AS(run_calibration(c, s.nominal, s.true_robot()),
                       "selection.design.features = jacobian; only maxdet, bait, lcmd use features",
                       ConfigError);
  c = dh_config(Method::Lcmd, s);
  c.selection.design.exchange = true;
  CHECK_THROWS_WITH_AS(
      run_calibration(c, s.nominal, s.true_robot()),
      doctest::Contains("selection.design.exchange = true; lcmd has no exchange pass"),
      ConfigError);
  c = dh_config(Method::Bait, s);
  c.selection.design.ridge = 0;
  CHECK_THROWS_WITH_AS(run_calibration(c, s.nominal, s.true_robot()),
                       "selection.design.ridge = 0.000000; must be > 0", ConfigError);
  c = dh_config(Method::MaxDet, s);
  c.selection.design.sketch_dim = 0;
  CHECK_THROWS_WITH_AS(run_calibration(c, s.nominal, s.true_robot()),
                       "selection.design.sketch_dim = 0; must be >= 1", ConfigError);
}
