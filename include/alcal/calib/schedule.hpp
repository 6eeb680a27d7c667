#pragma once
// How many poses a calibration measures, when, and how often it is repeated.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace alcal {

inline constexpr Eigen::Index kBatch = 250;  // the thesis's smallest batch
inline constexpr int kIterations = 5;
inline constexpr Eigen::Index kTestSize = 1000;  // thesis §4.4

struct ScheduleSettings {
  Eigen::Index batch = kBatch;  // k: configurations measured per iteration
  int iterations = kIterations;
  // Measured poses after each iteration (strictly increasing, e.g. 25, 50, 100, 250):
  // when set, replaces batch and iterations (iteration i measures counts[i] - counts[i-1]).
  std::vector<Eigen::Index> pose_counts;
  int repetitions = 1;
  std::uint64_t seed = 1;              // repetition r uses seed + r
  Eigen::Index test_size = kTestSize;  // random test configurations of the true robot
};
void validate(const ScheduleSettings& s);  // throws FieldError naming the member
// Throws FieldError (pose_counts or batch) when the schedule measures more poses than a
// pool of `pool` candidates holds.
void validate_fits_pool(const ScheduleSettings& s, Eigen::Index pool);
int iteration_count(const ScheduleSettings& s);
Eigen::Index batch_size(const ScheduleSettings& s, int iteration);  // 1-based
// The poses measured once every iteration has run.
Eigen::Index total_poses(const ScheduleSettings& s);

}  // namespace alcal
