#include "alcal/core/isa.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdlib>
#include <string>

#include "alcal/core/error.hpp"
#include "isa_support.hpp"

using namespace alcal;

namespace {

std::string refusal(const std::vector<Isa>& available, const char* forced) {
  try {
    choose_isa(available, std::string_view(forced), "ALCAL_ISA");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("the dispatcher picks the best available variant and refuses what is missing") {
  using enum Isa;
  CHECK(choose_isa({Generic}, std::nullopt, "x") == Generic);
  CHECK(choose_isa({Generic, Avx2}, std::nullopt, "x") == Avx2);
  CHECK(choose_isa({Generic, Avx2, Avx512}, std::nullopt, "x") == Avx512);
  CHECK(choose_isa({Generic, Avx2, Avx512}, "avx2", "x") == Avx2);
  CHECK(choose_isa({Generic, Avx2}, "generic", "x") == Generic);
  // A machine with AVX2 but no AVX-512 (most laptops, Zen 2 and 3).
  const std::string missing = refusal({Generic, Avx2}, "avx512");
  CHECK(missing.find("ALCAL_ISA = avx512") != std::string::npos);
  CHECK(missing.find("available: generic, avx2") != std::string::npos);
  const std::string unknown = refusal({Generic, Avx2, Avx512}, "sse9");
  CHECK(unknown.find("ALCAL_ISA = sse9: unknown instruction set") != std::string::npos);
  for (Isa isa : {Generic, Avx2, Avx512}) CHECK(parse_isa(isa_name(isa)) == isa);
}

TEST_CASE("this machine's variants: the active one is the best supported, set_isa forces any") {
  const std::vector<Isa> supported = supported_isas();
  REQUIRE(!supported.empty());
  CHECK(supported.front() == Isa::Generic);
  const std::vector<Isa> compiled = compiled_isas();
  for (Isa isa : supported)
    CHECK(std::find(compiled.begin(), compiled.end(), isa) != compiled.end());
  // ALCAL_ISA may force one for the whole suite (tests/CMakeLists.txt runs it so).
  if (!std::getenv("ALCAL_ISA")) CHECK(active_isa() == supported.back());
  for (Isa isa : supported) {
    const test::ForcedIsa forced(isa);
    CHECK(active_isa() == isa);
  }
  for (Isa isa : compiled)
    if (std::find(supported.begin(), supported.end(), isa) == supported.end())
      CHECK_THROWS_AS(set_isa(isa), ConfigError);
}
