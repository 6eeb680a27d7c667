#include "alcal/nn/micro_kernel.hpp"

#include "alcal/core/isa.hpp"
#include "alcal/core/rng.hpp"
#include "isa/variants.hpp"

namespace alcal {

namespace {

// The epilogue of one output, shared by the fallback (and the reference of the tiles'
// semantics): the same operations in the same order as the vector code.
inline void finish_scalar(float v, int r, long j, long ldc, float* c, const KernelEpilogue& e) {
  if (e.bias) v += e.bias[r];
  if (e.multiply) v *= e.multiply[r + j * ldc];
  if (e.relu) {
    float g = v > 0.0f ? 1.0f : 0.0f;
    if (e.column_hash) {
      const std::uint64_t word = mix64(e.column_hash[j] + std::uint64_t(r / 2));
      const auto bits = static_cast<std::uint32_t>(r % 2 ? word >> 32 : word);
      g = bits >= e.threshold && v > 0.0f ? e.keep_scale : 0.0f;
      v = v * g;
    } else {
      v = v > 0.0f ? v : 0.0f;
    }
    if (e.deriv) e.deriv[r + j * ldc] = g;
  }
  c[r + j * ldc] = v;
}

void gemm_plain(int m, int n, int k, const float* a, long lda, const float* b, long b_inner,
                long b_col, float* c, long ldc, const KernelEpilogue& e) {
  for (long j = 0; j < n; ++j)
    for (int r = 0; r < m; ++r) {
      float s = 0.0f;
      for (int i = 0; i < k; ++i) s += a[r + i * lda] * b[i * b_inner + j * b_col];
      finish_scalar(s, r, j, ldc, c, e);
    }
}

}  // namespace

bool kernel_vectorized() { return active_isa() != Isa::Generic; }

void kernel_transpose(int rows, int cols, const float* src, long lds, float* dst, long ldd) {
  int block = 0;  // the side of the square blocks a vector variant transposed
#ifdef ALCAL_HAVE_X86_KERNELS
  switch (active_isa()) {
    case Isa::Avx512:
      block = kernel_variants::transpose_blocks_avx512(rows, cols, src, lds, dst, ldd);
      break;
    case Isa::Avx2:
      block = kernel_variants::transpose_blocks_avx2(rows, cols, src, lds, dst, ldd);
      break;
    case Isa::Generic:
      break;
  }
#endif
  // What the blocks left: the rows below the last full block of their columns, and the
  // columns past the last full block.
  const int block_cols = block ? cols / block * block : 0;
  const int block_rows = block ? rows / block * block : 0;
  for (int c = 0; c < block_cols; ++c)
    for (int r = block_rows; r < rows; ++r) dst[c + r * ldd] = src[r + c * lds];
  for (int c = block_cols; c < cols; ++c)
    for (int r = 0; r < rows; ++r) dst[c + r * ldd] = src[r + c * lds];
}

void kernel_gemm(int m, int n, int k, const float* a, long lda, const float* b, long b_inner,
                 long b_col, float* c, long ldc, const KernelEpilogue& e) {
#ifdef ALCAL_HAVE_X86_KERNELS
  if (b_inner == 1 || b_col == 1) switch (active_isa()) {
      case Isa::Avx512:
        return kernel_variants::gemm_avx512(m, n, k, a, lda, b, b_inner, b_col, c, ldc, e);
      case Isa::Avx2:
        return kernel_variants::gemm_avx2(m, n, k, a, lda, b, b_inner, b_col, c, ldc, e);
      case Isa::Generic:
        break;
    }
#endif
  gemm_plain(m, n, k, a, lda, b, b_inner, b_col, c, ldc, e);
}

}  // namespace alcal
