#pragma once
// The instruction sets the network's kernels are compiled for, and the one they run.
// A build carries every variant its target has (x86-64: generic, AVX2+FMA, AVX-512), so
// one binary runs anywhere; the best variant the CPU supports is chosen at the first
// use, unless the environment's ALCAL_ISA or set_isa() forces one.
//
// The variants' results: avx2 and avx512 give the same bits (the same fused multiply-adds
// in the same order); generic uses Eigen's products, whose bits differ from theirs.
#include <optional>
#include <string_view>
#include <vector>

namespace alcal {

// In ascending order of preference.
enum class Isa { Generic, Avx2, Avx512 };

std::string_view isa_name(Isa isa);  // "generic", "avx2", "avx512"
std::optional<Isa> parse_isa(std::string_view name);

// The variants this build carries, in ascending order of preference.
std::vector<Isa> compiled_isas();
// The variants this build carries and this CPU (and its OS) can run.
std::vector<Isa> supported_isas();

// The best of `available` (ascending order), or the one `forced` names. Throws ConfigError
// naming the request and the available variants when it is unknown or not available.
// `origin` says where the request came from ("ALCAL_ISA", for example).
Isa choose_isa(const std::vector<Isa>& available, std::optional<std::string_view> forced,
               std::string_view origin);

// The variant the kernels run: decided at the first call from supported_isas() and the
// environment variable ALCAL_ISA (a ConfigError if that names a variant this machine
// cannot run), or the last set_isa().
Isa active_isa();

// Forces a variant for the rest of the process: for tests, benchmarks and a command-line
// option, called before any work (a network trained under one variant and evaluated under
// another gives results neither alone gives). Throws ConfigError if it is not supported.
void set_isa(Isa isa);

}  // namespace alcal
