#include <doctest/doctest.h>

#include "alcal/calib/calibration.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/robot_file.hpp"

using namespace alcal;

TEST_CASE("each stopping rule stops where a hand-computed example says it must") {
  StoppingRules budget;
  budget.max_poses = 500;
  CHECK(stopping_rule(budget, 499, {}, 0) == "");
  CHECK(stopping_rule(budget, 500, {}, 0) == "budget");

  StoppingRules target;
  target.target_mm = 5.0;
  CHECK(stopping_rule(target, 100, {9.0, 6.0, 5.2}, 0) == "");
  CHECK(stopping_rule(target, 100, {9.0, 6.0, 5.2, 5.0}, 0) == "target");

  // Plateau: less than 1 % improvement over the last 2 batches.
  StoppingRules plateau;
  plateau.plateau_percent = 1.0;
  plateau.plateau_batches = 2;
  CHECK(stopping_rule(plateau, 100, {10.0, 9.0}, 0) == "");        // not enough history
  CHECK(stopping_rule(plateau, 100, {10.0, 9.0, 8.95}, 0) == "");  // (10 - 8.95)/10 = 10.5 %
  CHECK(stopping_rule(plateau, 100, {10.0, 9.0, 8.95, 8.94}, 0) ==
        "plateau");  // (9 - 8.94)/9 = 0.67 %
  CHECK(stopping_rule(plateau, 100, {10.0, 9.0, 8.95, 9.5}, 0) == "plateau");  // got worse

  StoppingRules unc;
  unc.uncertainty_below = 0.3;
  CHECK(stopping_rule(unc, 100, {}, 0.31) == "");
  CHECK(stopping_rule(unc, 100, {}, 0.29) == "uncertainty");

  StoppingRules bad;
  bad.plateau_percent = 1;
  CHECK_THROWS_WITH_AS(validate(bad),
                       "plateau_percent and plateau_batches go together (both > 0, or both 0)",
                       ConfigError);
}

TEST_CASE("a calibration stops at its pose budget and reports the rule and the true error") {
  CalibrationConfig c;
  c.preset = preset_by_name("default");
  c.preset.pretrain_samples = 100;
  c.preset.pretrain.epochs = 1;
  c.preset.calibrate.epochs = 2;
  c.selection.method = Method::Random;
  c.schedule.batch = 40;
  c.schedule.iterations = 10;
  c.selection.pool_size = 500;
  c.schedule.test_size = 100;
  c.stopping.max_poses = 100;
  c.stopping.target_mm = 0.001;  // never reached: exercises the held-out validation
  const auto recs = run_calibration(c, default_robot(), default_robot());
  REQUIRE(recs.size() == 4);  // pretrained + 40 + 40 + 20 (the last batch cut to the budget)
  CHECK(recs.back().stopped_by == "budget");
  CHECK(recs.back().n_train == 80);  // every 5th of the 100 measured poses is held out
  CHECK(recs.back().validation_mm > 0);
  CHECK(recs[1].stopped_by.empty());
}
