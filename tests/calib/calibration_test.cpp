#include "alcal/calib/calibration.hpp"

#include <doctest/doctest.h>

#include "alcal/core/error.hpp"
#include "alcal/io/robot_file.hpp"

using namespace alcal;

namespace {
// A weakly pretrained network that the calibration batches must improve.
CalibrationConfig small_config(Method m, bool query) {
  CalibrationConfig c;
  c.preset = preset_by_name("default");
  c.preset.pretrain_samples = 100;
  c.preset.pretrain.epochs = 2;
  c.preset.calibrate.epochs = 25;
  c.preset.calibrate.learning_rate = 2e-3;
  c.preset.replay_ratio = 0;
  c.selection.method = m;
  c.selection.mode = query ? SelectionMode::Query : SelectionMode::Pool;
  c.schedule.batch = 150;
  c.schedule.iterations = 2;
  c.selection.pool_size = 1500;
  c.schedule.test_size = 300;
  c.selection.query.evaluations = 60;
  c.schedule.seed = 3;
  return c;
}
}  // namespace

TEST_CASE("small calibrations run end to end for every method and mode and the errors decrease") {
  const DhChain robot = default_robot();
  for (Method m : {Method::Random, Method::Gsx, Method::Igs, Method::Mcd})
    for (bool query : {false, true}) {
      CAPTURE(to_string(m));
      CAPTURE(query);
      const auto recs = run_calibration(small_config(m, query), robot, robot);
      REQUIRE(recs.size() == 3);
      CHECK(recs[0].n_train == 0);
      CHECK(recs[2].n_train == 300);
      CHECK(recs[2].errors.position_mm < 0.8 * recs[0].errors.position_mm);
      CHECK(recs[2].errors.geodesic_deg < recs[0].errors.geodesic_deg);
    }
}

TEST_CASE("calibration results do not depend on the thread count" * doctest::test_suite("slow")) {
  const DhChain robot = default_robot();
  for (Method m : {Method::Igs, Method::Mcd}) {
    auto a = small_config(m, false), b = a;
    a.threads = 1;
    b.threads = 2;
    const auto ra = run_calibration(a, robot, robot), rb = run_calibration(b, robot, robot);
    for (std::size_t i = 0; i < ra.size(); ++i) {
      CHECK(ra[i].errors.position_mm == rb[i].errors.position_mm);
      CHECK(ra[i].errors.angular_rad == rb[i].errors.angular_rad);
    }
  }
}

TEST_CASE("bad calibration configurations name their field") {
  const DhChain robot = default_robot();
  auto c = small_config(Method::Gsx, false);
  c.schedule.iterations = 0;
  CHECK_THROWS_WITH_AS(run_calibration(c, robot, robot), "schedule.iterations = 0; must be >= 1",
                       ConfigError);
  c = small_config(Method::Gsx, false);
  c.schedule.batch = 1000;
  CHECK_THROWS_WITH_AS(
      run_calibration(c, robot, robot),
      "schedule.batch = 1000; batch x iterations (2000) is larger than the pool (1500)",
      ConfigError);
  c = small_config(Method::Gsx, false);
  c.selection.pool_size = -5;
  CHECK_THROWS_WITH_AS(run_calibration(c, robot, robot), "selection.pool_size = -5; must be >= 1",
                       ConfigError);
}

TEST_CASE("routing a batch measures the same kind of batch with less joint travel") {
  const DhChain robot = default_robot();
  auto c = small_config(Method::Gsx, false);
  const auto picked = run_calibration(c, robot, robot);
  c.selection.route_batches = true;
  const auto routed = run_calibration(c, robot, robot);
  for (std::size_t i = 1; i < picked.size(); ++i) {
    CAPTURE(i);
    CHECK(routed[i].travel_deg > 0);
    CHECK(routed[i].travel_deg <
          0.5 * picked[i].travel_deg);  // GSx spreads its picks: a route halves the motion
  }
}
