#pragma once
// The instruction-set variants of the micro-kernels (micro_kernel.hpp states their
// contract), one translation unit each, compiled with that set's flags; micro_kernel.cpp
// calls the one active_isa() names.
//
// Those units include nothing with inline functions but the intrinsics: an inline function
// compiled there with AVX-512 and also elsewhere without would be one symbol, and the
// linker may keep either copy (tests/CMakeLists.txt checks that they define no weak symbol).
#include "alcal/nn/micro_kernel.hpp"

namespace alcal::kernel_variants {

void gemm_avx512(int m, int n, int k, const float* a, long lda, const float* b, long b_inner,
                 long b_col, float* c, long ldc, const KernelEpilogue& e);
// kernel_transpose's full square blocks only; returns their side (the caller transposes
// the rows and columns left over).
int transpose_blocks_avx512(int rows, int cols, const float* src, long lds, float* dst, long ldd);

void gemm_avx2(int m, int n, int k, const float* a, long lda, const float* b, long b_inner,
               long b_col, float* c, long ldc, const KernelEpilogue& e);
int transpose_blocks_avx2(int rows, int cols, const float* src, long lds, float* dst, long ldd);

}  // namespace alcal::kernel_variants
