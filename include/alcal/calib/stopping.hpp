#pragma once
// When to stop measuring. Each rule is off by default (0); the first rule that holds
// after an iteration stops the calibration, and the run reports which one, at how many
// measured poses, and — in simulation — the true test error there, so that the rules
// themselves can be compared. The validation rules estimate the error without the
// hidden test set: every `validation_every`-th measured pose is held out of training.
#include <string>
#include <vector>

namespace alcal {

struct StoppingRules {
  long max_poses =
      0;  // budget: stop once this many poses are measured (the last batch is cut to fit)
  double target_mm = 0;        // stop when the validation position error <= target [mm]
  double plateau_percent = 0;  // stop when the validation error improved by less than this [%] ...
  int plateau_batches = 0;     // ... over the last `plateau_batches` batches
  double uncertainty_below = 0;  // stop when McD's mean uncertainty on the pool falls below this
  int validation_every = 5;      // hold out every n-th measured pose when a validation rule is on
  bool needs_validation() const { return target_mm > 0 || plateau_batches > 0; }
  bool any() const { return max_poses > 0 || needs_validation() || uncertainty_below > 0; }
};
void validate(const StoppingRules& r);  // throws ConfigError naming the field

// The rule that stops after an iteration ("budget", "target", "plateau", "uncertainty"),
// or "" to go on. measured: poses measured so far; validation_mm: the validation error
// after each iteration so far (oldest first); uncertainty: McD's mean pool uncertainty
// now (ignored unless that rule is on).
std::string stopping_rule(const StoppingRules& r, long measured,
                          const std::vector<double>& validation_mm, double uncertainty);

}  // namespace alcal
