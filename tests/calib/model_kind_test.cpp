// The hybrid and DH model kinds on the shipped scenarios, at small sizes.
#include <doctest/doctest.h>

#include "alcal/calib/calibration.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/scenario_file.hpp"
#include "test_support.hpp"

using namespace alcal;

namespace {
CalibrationConfig realistic_config(ModelKind kind, Method method, const Scenario& s) {
  CalibrationConfig c;
  c.preset = preset_by_name("default");
  c.preset.residual_steps = 600;
  c.model.kind = kind;
  c.selection.method = method;
  c.schedule.pose_counts = {20, 60, 150};
  c.selection.pool_size = 2000;
  c.schedule.test_size = 300;
  c.noise = s.noise;
  c.schedule.seed = 5;
  return c;
}
}  // namespace

TEST_CASE("DH identification reaches the measurement noise on the geometric scenario") {
  const Scenario s = load_scenario(test::data_path("scenarios/geometric.toml"));
  const auto recs = run_calibration(realistic_config(ModelKind::Dh, Method::Random, s), s.nominal,
                                    s.true_robot());
  REQUIRE(recs.size() == 4);
  CHECK(recs[0].errors.position_mm > 5.0);  // the nominal model is centimetres off
  CHECK(recs[3].n_train == 150);
  // Noise-free test poses: the identified robot is closer to the truth than one noisy
  // measurement (mean norm of 3-D noise of 0.1 mm per axis: 0.16 mm).
  CHECK(recs[3].errors.position_mm < s.noise.position_mm);
  CHECK(recs[3].errors.geodesic_deg < s.noise.rotation_deg);
  // With nothing beyond a DH table to learn, the hybrid's held-out poses keep its
  // network from fitting the noise: it stays at the identified robot's accuracy.
  const auto hybrid = run_calibration(realistic_config(ModelKind::Hybrid, Method::Random, s),
                                      s.nominal, s.true_robot());
  CHECK(hybrid[3].errors.position_mm < s.noise.position_mm);
  auto all_poses = realistic_config(ModelKind::Hybrid, Method::Random, s);
  all_poses.preset.residual_holdout = 0;
  const auto overfit = run_calibration(all_poses, s.nominal, s.true_robot());
  CHECK(hybrid[3].errors.position_mm < overfit[3].errors.position_mm);
}

TEST_CASE(
    "on the compliant scenario the hybrid model beats DH identification, which beats the plain "
    "MLP") {
  const Scenario s = load_scenario(test::data_path("scenarios/compliant.toml"));
  const TrueRobot truth = s.true_robot();
  const auto dh =
      run_calibration(realistic_config(ModelKind::Dh, Method::Random, s), s.nominal, truth);
  const auto hybrid =
      run_calibration(realistic_config(ModelKind::Hybrid, Method::Random, s), s.nominal, truth);
  const auto nominal_base = [&] {
    auto c = realistic_config(ModelKind::Hybrid, Method::Random, s);
    c.model.base = HybridBase::Nominal;
    return run_calibration(c, s.nominal, truth);
  }();
  auto c = realistic_config(ModelKind::Mlp, Method::Random, s);
  c.preset.pretrain_samples = 2000;
  c.preset.pretrain.epochs = 20;
  const auto mlp = run_calibration(c, s.nominal, truth);
  // Iteration 0: the hybrid is exactly its base, the nominal robot, as DH before identification.
  CHECK(hybrid[0].errors.position_mm == doctest::Approx(dh[0].errors.position_mm).epsilon(1e-9));
  CHECK(dh[3].errors.position_mm > 0.3);  // compliance and encoder errors are beyond a DH table
  CHECK(hybrid[3].errors.position_mm < 0.9 * dh[3].errors.position_mm);
  CHECK(dh[3].errors.position_mm < mlp[3].errors.position_mm);
  CHECK(nominal_base[3].errors.position_mm < nominal_base[0].errors.position_mm / 4);
}

TEST_CASE("hybrid and DH runs are deterministic and do not depend on the thread count" *
          doctest::test_suite("slow")) {
  const Scenario s = load_scenario(test::data_path("scenarios/compliant.toml"));
  for (Method m : {Method::Igs, Method::Mcd}) {
    auto a = realistic_config(ModelKind::Hybrid, m, s), b = a;
    a.schedule.pose_counts = b.schedule.pose_counts = {10, 30};
    a.preset.residual_steps = b.preset.residual_steps = 100;
    b.threads = 2;
    const auto ra = run_calibration(a, s.nominal, s.true_robot()),
               rb = run_calibration(b, s.nominal, s.true_robot());
    REQUIRE(ra.size() == rb.size());
    for (std::size_t i = 0; i < ra.size(); ++i)
      CHECK(ra[i].errors.position_mm == rb[i].errors.position_mm);
  }
}

TEST_CASE("query-mode selectors synthesize poses for the hybrid model") {
  const Scenario s = load_scenario(test::data_path("scenarios/compliant.toml"));
  for (Method m : {Method::Igs, Method::Mcd}) {
    auto c = realistic_config(ModelKind::Hybrid, m, s);
    c.selection.mode = SelectionMode::Query;
    c.selection.query.evaluations = 40;
    c.schedule.pose_counts = {10, 20};
    c.preset.residual_steps = 50;
    const auto recs = run_calibration(c, s.nominal, s.true_robot());
    REQUIRE(recs.size() == 3);
    CHECK(recs[2].n_train == 20);
    CHECK(recs[2].errors.position_mm < recs[0].errors.position_mm / 5);
  }
}

TEST_CASE("model kind settings are checked") {
  const Scenario s = load_scenario(test::data_path("scenarios/geometric.toml"));
  auto c = realistic_config(ModelKind::Dh, Method::Igs, s);
  CHECK_THROWS_WITH_AS(
      run_calibration(c, s.nominal, s.true_robot()),
      "selection.method = igs; model kind dh has no network to predict with or drop out of: "
      "use random, gsx, maxdet, bait, lcmd, auto",
      ConfigError);
  c = realistic_config(ModelKind::Hybrid, Method::Random, s);
  c.schedule.pose_counts = {10, 10};
  CHECK_THROWS_WITH_AS(run_calibration(c, s.nominal, s.true_robot()),
                       "schedule.pose_counts = 10; the counts must be >= 1 and strictly increasing",
                       ConfigError);
  c.schedule.pose_counts = {10, 5000};
  CHECK_THROWS_WITH_AS(run_calibration(c, s.nominal, s.true_robot()),
                       "schedule.pose_counts = 5000; more poses than the pool holds (2000)",
                       ConfigError);
  CHECK_THROWS_WITH_AS(model_kind_from_string("gp"),
                       "unknown model kind 'gp' (valid: mlp, hybrid, dh)", ConfigError);
}
