// Prints `result,0x<digest>` for each kind of result (tools/cross-test compares machines).
#include <cstdio>

#include "embedded/result_digests.hpp"

int main() {
  for (const auto& r : alcal::test::result_digests())
    std::printf("%s,0x%016llx\n", r.result.c_str(), static_cast<unsigned long long>(r.digest));
  return 0;
}
