#pragma once
// The hidden units' tanh.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

namespace alcal {

// tanh for float networks, without branches so that Mlp's loops over units vectorize (std::tanh
// is a library call per unit, four times a ReLU layer's cost): the odd Taylor series
// below |x| = 1/8, where the exponential form cancels, and (e - 1) / (e + 1) with
// e = e^{2|x|} = 2^n · P(r) above, r = 2|x| - n·ln 2 in [-ln2/2, ln2/2] and P the
// degree-7 Taylor polynomial of e^r. A few ulp from tanhf; the same bits for every
// unit, batch layout and thread count. Double networks (the gradient tests) keep
// std::tanh.
inline float tanh_unit(float x) {
  // |x| clamped to 9 (tanh(9) rounds to 1) on the bits: for non-negative floats integer
  // order is float order, and an integer min vectorizes where a float branch does not.
  const std::int32_t bits = std::bit_cast<std::int32_t>(x) & 0x7fffffff;
  const float ax = std::bit_cast<float>(std::min(bits, std::bit_cast<std::int32_t>(9.0f)));
  const float y = 2 * ax;
  // The nearest integer to y / ln 2 (y >= 0, so truncation is floor; std::floor would
  // not vectorize, nor would std::lround).
  // NOLINTNEXTLINE(bugprone-incorrect-roundings): y >= 0, so + 0.5 and truncation round.
  const auto ni = static_cast<std::int32_t>(y * 1.44269504f + 0.5f);
  const auto n = static_cast<float>(ni);
  const float r = (y - n * 0.693145751953125f) - n * 1.42860677e-06f;  // ln 2 in two parts
  const float p =
      1 + r * (1 + r * (0.5f +
                        r * (1.f / 6 + r * (1.f / 24 + r * (1.f / 120 +
                                                            r * (1.f / 720 + r * (1.f / 5040)))))));
  const float e = p * std::bit_cast<float>((ni + 127) << 23);
  const float x2 = ax * ax;
  const float series =
      ax * (1 + x2 * (-1.f / 3 + x2 * (2.f / 15 + x2 * (-17.f / 315 + x2 * (62.f / 2835)))));
  // Both branches computed and blended with an exact 0/1 weight: a select of a division
  // would stay a branch (the division might trap, for all the compiler knows).
  const float exponential = (e - 1) / (e + 1);
  const float w = ax < 0.125f ? 1.0f : 0.0f;
  return std::copysign(w * series + (1 - w) * exponential, x);
}
inline double tanh_unit(double x) { return std::tanh(x); }

}  // namespace alcal
