#include "alcal/calib/schedule.hpp"

#include <string>

#include "alcal/core/error.hpp"

namespace alcal {

void validate(const ScheduleSettings& s) {
  auto fail = [](const std::string& field, const std::string& value, const std::string& why) {
    throw FieldError(field, " = " + value + "; " + why);
  };
  for (std::size_t i = 0; i < s.pose_counts.size(); ++i)
    if (s.pose_counts[i] < 1 || (i && s.pose_counts[i] <= s.pose_counts[i - 1]))
      fail("pose_counts", std::to_string(s.pose_counts[i]),
           "the counts must be >= 1 and strictly increasing");
  if (s.pose_counts.empty()) {
    if (s.batch < 1) fail("batch", std::to_string(s.batch), "must be >= 1");
    if (s.iterations < 1) fail("iterations", std::to_string(s.iterations), "must be >= 1");
  }
  if (s.repetitions < 1) fail("repetitions", std::to_string(s.repetitions), "must be >= 1");
  if (s.test_size < 1) fail("test_size", std::to_string(s.test_size), "must be >= 1");
}

void validate_fits_pool(const ScheduleSettings& s, Eigen::Index pool) {
  if (total_poses(s) <= pool) return;
  if (!s.pose_counts.empty())
    throw FieldError("pose_counts", " = " + std::to_string(s.pose_counts.back()) +
                                        "; more poses than the pool holds (" +
                                        std::to_string(pool) + ")");
  throw FieldError("batch", " = " + std::to_string(s.batch) + "; batch x iterations (" +
                                std::to_string(s.batch * s.iterations) +
                                ") is larger than the pool (" + std::to_string(pool) + ")");
}

int iteration_count(const ScheduleSettings& s) {
  return s.pose_counts.empty() ? s.iterations : int(s.pose_counts.size());
}

Eigen::Index batch_size(const ScheduleSettings& s, int it) {
  if (s.pose_counts.empty()) return s.batch;
  const auto i = std::size_t(it - 1);
  return s.pose_counts[i] - (i ? s.pose_counts[i - 1] : 0);
}

Eigen::Index total_poses(const ScheduleSettings& s) {
  return s.pose_counts.empty() ? s.batch * s.iterations : s.pose_counts.back();
}

}  // namespace alcal
