#include "alcal/nn/activation.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>

using namespace alcal;

TEST_CASE("the float tanh is within a few ulp of the exact tanh, odd, and saturates to ±1") {
  double worst_ulps = 0;
  for (int i = -400000; i <= 400000; ++i) {
    const float x = float(i) * 5e-5f;  // [-20, 20], dense around the 1/8 switch
    const double exact = std::tanh(double(x));
    const float got = tanh_unit(x);
    const double ulp = std::max(std::abs(exact) * std::numeric_limits<float>::epsilon(),
                                double(std::numeric_limits<float>::denorm_min()));
    worst_ulps = std::max(worst_ulps, std::abs(double(got) - exact) / ulp);
    REQUIRE(tanh_unit(-x) == -got);
  }
  CHECK(worst_ulps <= 4);
  CHECK(tanh_unit(0.0f) == 0.0f);
  CHECK(tanh_unit(30.0f) == 1.0f);
  CHECK(tanh_unit(-1e30f) == -1.0f);
  CHECK(std::abs(tanh_unit(1e-30f) - 1e-30f) <= 1e-37f);
}
