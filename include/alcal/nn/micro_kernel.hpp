#pragma once
// The network's single-precision matrix products as register-blocked micro-kernels
// (tiles of 32 rows × 12 columns of accumulators), with the layer's bias, ReLU, dropout
// mask and derivative applied in registers before the store. The shapes are the MLP's:
// a few hundred rows, 7 to 256 inner terms, 10 to 256 columns per call.
//
// Dispatch at run time (core/isa.hpp): the AVX-512 or AVX2 tiles, written with
// intrinsics, where the CPU has them; otherwise a plain-loop fallback computes the same
// function (used by tests; Mlp keeps Eigen's products there, see mlp.cpp).
#include <cstdint>

namespace alcal {

// Whether kernel_gemm runs vector tiles under the active instruction set (and so
// Mlp<float> uses it).
bool kernel_vectorized();

// What happens to each finished output v = (A·B)(r, j) before it is stored.
struct KernelEpilogue {
  const float* bias = nullptr;      // v += bias[r]
  const float* multiply = nullptr;  // v *= multiply[r + j·ldc] (backprop: the derivative)
  bool relu = false;                // v = max(v, 0), with derivative 1 (kept) or 0
  // Dropout (with relu): unit r of column j is kept iff 32-bit word r of the words
  // mix64(column_hash[j] + r/2) (low half first) is >= threshold; a kept unit is scaled
  // by keep_scale. The same mask as Mlp's scalar epilogue.
  const std::uint64_t* column_hash = nullptr;
  std::uint32_t threshold = 0;
  float keep_scale = 1;
  float* deriv = nullptr;  // with relu: the derivative (mask included) at r + j·ldc
};

// C (m × n, column stride ldc) = A · B, then the epilogue. A is m × k with contiguous
// columns (column stride lda); B(i, j) = b[i·b_inner + j·b_col], so B may be a
// column-major matrix (b_inner = 1) or the transpose of one (b_col = 1). Every output
// sums its k products in order i = 0..k-1 from zero: the result of a column does not
// depend on n, on the other columns or on the thread that computes it.
void kernel_gemm(int m, int n, int k, const float* a, long lda, const float* b, long b_inner,
                 long b_col, float* c, long ldc, const KernelEpilogue& e = {});

// dst (cols × rows, column stride ldd) = src^T, src rows × cols with column stride lds:
// the packing of W^T for the backward deltas (16 × 16 blocks in registers).
void kernel_transpose(int rows, int cols, const float* src, long lds, float* dst, long ldd);

}  // namespace alcal
