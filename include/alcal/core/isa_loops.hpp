#pragma once
// Plain loops compiled for the active instruction set: run_for_isa(body) calls body(tag) from
// a function built for AVX-512, AVX2+FMA or the baseline (core/isa.hpp's active_isa()), so
// the compiler vectorizes body's loops as wide as the CPU allows in a portable build; the
// tag (an IsaTag) tells body which, at compile time (for register blocking, say).
//
// body must be a generic lambda marked ALCAL_INLINE: it is inlined into each variant and compiled
// there with that variant's instructions. What it calls and the compiler does not inline
// keeps the baseline code, so no symbol shared with other translation units is ever built
// with wider instructions (the hazard of compiling a whole file with -mavx512f). Eigen's own
// vector code is chosen by the preprocessor: it stays the baseline's inside body; the gain
// is in plain loops over raw pointers.
#include "alcal/core/isa.hpp"

#if defined(__GNUC__)
#define ALCAL_INLINE __attribute__((always_inline))
#else
#define ALCAL_INLINE
#endif

#include <type_traits>

namespace alcal {

template <Isa kIsa>
using IsaTag = std::integral_constant<Isa, kIsa>;

// Eight doubles as one GCC/clang vector: one AVX-512 register, two AVX2 ones, four SSE2 or
// NEON ones, so loops written with it sum in the same order on every variant. Load and
// store with __builtin_memcpy (unaligned); never pass or return one (its calling
// convention depends on the flags).
using WideLane = double __attribute__((vector_size(8 * sizeof(double))));
inline constexpr int kWideLanes = 8;

// One register of doubles of a variant (element-wise loops, whose bits do not depend on
// the width): 8 for AVX-512, 4 for AVX2, 2 for the baseline's SSE2 or NEON.
template <Isa kIsa>
struct IsaLane {
  using type = double __attribute__((vector_size(16)));
};
template <>
struct IsaLane<Isa::Avx2> {
  using type = double __attribute__((vector_size(32)));
};
template <>
struct IsaLane<Isa::Avx512> {
  using type = double __attribute__((vector_size(64)));
};

// The vector registers of a variant, counted in WideLanes.
template <Isa kIsa>
inline constexpr int kWideRegisters = kIsa == Isa::Avx512 ? 32
                                      : kIsa == Isa::Avx2 ? 8
                                                          : 4;

#ifdef ALCAL_HAVE_X86_KERNELS
namespace isa_detail {
template <class Body>
__attribute__((target("avx2,fma,avx512f,avx512dq"))) void run_avx512(Body& body) {
  body(IsaTag<Isa::Avx512>{});
}
template <class Body>
__attribute__((target("avx2,fma"))) void run_avx2(Body& body) {
  body(IsaTag<Isa::Avx2>{});
}
}  // namespace isa_detail
#endif

template <class Body>
void run_for_isa(Body&& body) {
#ifdef ALCAL_HAVE_X86_KERNELS
  switch (active_isa()) {
    case Isa::Avx512:
      return isa_detail::run_avx512(body);
    case Isa::Avx2:
      return isa_detail::run_avx2(body);
    case Isa::Generic:
      break;
  }
#endif
  body(IsaTag<Isa::Generic>{});
}

}  // namespace alcal
