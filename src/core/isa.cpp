#include "alcal/core/isa.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdlib>
#include <string>

#include "alcal/core/error.hpp"

namespace alcal {

namespace {

constexpr std::array kNames{std::string_view("generic"), std::string_view("avx2"),
                            std::string_view("avx512")};

std::string joined(const std::vector<Isa>& isas) {
  std::string out;
  for (Isa isa : isas) out += (out.empty() ? "" : ", ") + std::string(isa_name(isa));
  return out;
}

bool cpu_runs(Isa isa) {
#ifdef ALCAL_HAVE_X86_KERNELS
  // GCC's and clang's CPU model also checks that the OS saves the vector registers.
  __builtin_cpu_init();
  const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  switch (isa) {
    case Isa::Generic:
      return true;
    case Isa::Avx2:
      return avx2;
    case Isa::Avx512:  // the tiles use F (arithmetic, masks) and DQ (64-bit products)
      return avx2 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
  }
  return false;
#else
  return isa == Isa::Generic;
#endif
}

// -1 until set_isa(); then the forced variant.
std::atomic<int> forced_isa{-1};

Isa detected_isa() {
  // A throw leaves the static uninitialized: every later call reports the same error.
  static const Isa chosen = [] {
    const char* env = std::getenv("ALCAL_ISA");
    std::optional<std::string_view> forced;
    if (env && *env) forced = env;
    return choose_isa(supported_isas(), forced, "ALCAL_ISA");
  }();
  return chosen;
}

}  // namespace

std::string_view isa_name(Isa isa) { return kNames[std::size_t(isa)]; }

std::optional<Isa> parse_isa(std::string_view name) {
  for (std::size_t i = 0; i < kNames.size(); ++i)
    if (kNames[i] == name) return Isa(i);
  return std::nullopt;
}

std::vector<Isa> compiled_isas() {
#ifdef ALCAL_HAVE_X86_KERNELS
  return {Isa::Generic, Isa::Avx2, Isa::Avx512};
#else
  return {Isa::Generic};
#endif
}

std::vector<Isa> supported_isas() {
  std::vector<Isa> out;
  for (Isa isa : compiled_isas())
    if (cpu_runs(isa)) out.push_back(isa);
  return out;
}

Isa choose_isa(const std::vector<Isa>& available, std::optional<std::string_view> forced,
               std::string_view origin) {
  if (!forced) return available.empty() ? Isa::Generic : available.back();
  const auto isa = parse_isa(*forced);
  const std::string request = std::string(origin) + " = " + std::string(*forced);
  if (!isa)
    throw ConfigError(request +
                      ": unknown instruction set; the variants are generic, avx2, avx512");
  if (std::find(available.begin(), available.end(), *isa) == available.end())
    throw ConfigError(request +
                      ": this machine or build cannot run it; available: " + joined(available));
  return *isa;
}

Isa active_isa() {
  const int forced = forced_isa.load(std::memory_order_relaxed);
  return forced >= 0 ? Isa(forced) : detected_isa();
}

void set_isa(Isa isa) {
  choose_isa(supported_isas(), isa_name(isa), "the instruction set");
  forced_isa.store(int(isa), std::memory_order_relaxed);
}

}  // namespace alcal
