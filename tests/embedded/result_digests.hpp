#pragma once
// Digests (FNV-1a of the bytes) of each kind of result the library computes from fixed
// seeds, so that builds for different machines can be compared byte for byte
// (tools/cross-test, docs/embedded.md) and reruns on one machine checked to be equal.
#include <cstdint>
#include <string>
#include <vector>

namespace alcal::test {

struct ResultDigest {
  std::string result;  // what was computed, and in which precision
  std::uint64_t digest;
};

std::vector<ResultDigest> result_digests();

}  // namespace alcal::test
