#pragma once
// The median of a sample, the robust centre the cell's starting values and outlier cuts use.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace alcal {

// The upper median (no averaging of the two middle values); 0 for an empty sample.
inline double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace alcal
