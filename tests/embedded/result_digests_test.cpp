// Same-platform determinism, on every machine the suite runs on (the x86 build and the
// cross builds under QEMU): every kind of result tools/cross-test compares between
// machines has the same bytes when computed again from the same seeds in one process.
#include "embedded/result_digests.hpp"

#include <doctest/doctest.h>

TEST_CASE("every result has the same bytes when computed again from the same seeds") {
  const auto first = alcal::test::result_digests();
  const auto second = alcal::test::result_digests();
  REQUIRE(first.size() == second.size());
  for (std::size_t i = 0; i < first.size(); ++i) {
    CAPTURE(first[i].result);
    CHECK(first[i].result == second[i].result);
    CHECK(first[i].digest == second[i].digest);
  }
}
