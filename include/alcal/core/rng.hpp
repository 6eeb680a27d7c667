#pragma once
// One explicit random-number generator, identical on every machine and compiler:
// xoshiro256** seeded through SplitMix64, with our own mappings to [0,1), integers
// and normals (std:: distributions are implementation-defined). No global state.
#include <cmath>
#include <cstdint>

namespace alcal {

// SplitMix64 finalizer: a good 64-bit mixing function; also the basis of the
// counter-based streams (`counter_hash`).
inline constexpr std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Counter-based random bits keyed by (key, a, b, c): the same value whatever the
// thread or the blocking that asks for it (used for dropout masks).
inline constexpr std::uint64_t counter_hash(std::uint64_t key, std::uint64_t a, std::uint64_t b,
                                            std::uint64_t c) {
  return mix64(mix64(mix64(mix64(key) ^ a) ^ b) ^ c);
}

// Top 53 bits of a 64-bit word as a double in [0,1).
inline constexpr double to_unit_double(std::uint64_t bits) {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : seed_(seed) {
    std::uint64_t z = seed;
    for (auto& s : s_) {
      z += 0x9e3779b97f4a7c15ULL;
      s = mix64(z - 0x9e3779b97f4a7c15ULL);
    }
  }

  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0,1).
  double uniform() { return to_unit_double(next()); }
  // Uniform in [lo,hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0,n), unbiased (rejection of the top partial range). n > 0.
  std::uint64_t below(std::uint64_t n) {
    const std::uint64_t threshold = (0 - n) % n;  // 2^64 mod n
    while (true) {
      const std::uint64_t r = next();
      if (r >= threshold) return r % n;
    }
  }
  // Standard normal by the Box–Muller transform (one value per call; no cached state).
  double normal() {
    const double u1 = 1.0 - uniform();  // (0,1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  // An independent stream for item i (keyed to the item, not to a thread).
  Rng fork(std::uint64_t i) const { return Rng(counter_hash(seed_, 0x666f726bULL, i, 0)); }
  // A fresh 64-bit key derived from this stream (e.g. for dropout masks).
  std::uint64_t key() { return next(); }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t seed_;
  std::uint64_t s_[4];
};

}  // namespace alcal
