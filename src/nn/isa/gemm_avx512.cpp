// The AVX-512 variant of the micro-kernels: tiles of 32 rows (two vectors of 16 floats)
// by 12 columns of accumulators. Compiled with -mavx512f -mavx512dq -mavx2 -mfma.
#include "variants.hpp"

#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
// GCC 12 reports `__Y` uninitialized inside its own AVX-512 shuffle intrinsics once they
// are inlined (GCC PR 105593, fixed in 13).
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif
#include <immintrin.h>

namespace alcal::kernel_variants {

namespace {

// Full unrolling of the loops over a tile's registers, so its accumulators stay in them.
#define ALCAL_UNROLL _Pragma("GCC unroll 16")

// splitmix64's finalizer on eight 64-bit lanes (mix64 in core/rng.hpp).
inline __m512i mix64x8(__m512i z) {
  z = _mm512_add_epi64(z, _mm512_set1_epi64(std::int64_t(0x9e3779b97f4a7c15ULL)));
  z = _mm512_mullo_epi64(_mm512_xor_si512(z, _mm512_srli_epi64(z, 30)),
                         _mm512_set1_epi64(std::int64_t(0xbf58476d1ce4e5b9ULL)));
  z = _mm512_mullo_epi64(_mm512_xor_si512(z, _mm512_srli_epi64(z, 27)),
                         _mm512_set1_epi64(std::int64_t(0x94d049bb133111ebULL)));
  return _mm512_xor_si512(z, _mm512_srli_epi64(z, 31));
}

// Rows r..r+15 of column j (lanes outside `rows` are neither read nor written).
inline void finish_vector(__m512 v, int r, __mmask16 rows, long j, long ldc, float* c,
                          const KernelEpilogue& e) {
  const long at = r + j * ldc;
  if (e.bias) v = _mm512_add_ps(v, _mm512_maskz_loadu_ps(rows, e.bias + r));
  if (e.multiply) v = _mm512_mul_ps(v, _mm512_maskz_loadu_ps(rows, e.multiply + at));
  if (e.relu) {
    const __mmask16 positive = _mm512_cmp_ps_mask(v, _mm512_setzero_ps(), _CMP_GT_OQ);
    __m512 g;
    if (e.column_hash) {
      const __m512i pairs =
          _mm512_add_epi64(_mm512_set1_epi64(std::int64_t(e.column_hash[j] + std::uint64_t(r / 2))),
                           _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0));
      const __mmask16 kept =
          _mm512_cmpge_epu32_mask(mix64x8(pairs), _mm512_set1_epi32(int(e.threshold)));
      g = _mm512_maskz_mov_ps(kept & positive, _mm512_set1_ps(e.keep_scale));
      v = _mm512_mul_ps(v, g);
    } else {
      g = _mm512_maskz_mov_ps(positive, _mm512_set1_ps(1.0f));
      v = _mm512_maskz_mov_ps(positive, v);
    }
    if (e.deriv) _mm512_mask_storeu_ps(e.deriv + at, rows, g);
  }
  _mm512_mask_storeu_ps(c + at, rows, v);
}

// One tile: 16·MV rows from r (the last vector masked by `last`) × NR columns from j0.
// b_inner == 1 (kColumns: B's columns contiguous) or b_col == 1 (B transposed).
template <int MV, int NR, bool kColumns>
inline void tile(int r, __mmask16 last, long j0, int k, const float* a, long lda, const float* b,
                 long ldb, float* c, long ldc, const KernelEpilogue& e) {
  __m512 acc[MV][NR];
  ALCAL_UNROLL for (int v = 0; v < MV; ++v) ALCAL_UNROLL for (int j = 0; j < NR; ++j) acc[v][j] =
      _mm512_setzero_ps();
  const float* ap = a + r;
  const float* bp = kColumns ? b + j0 * ldb : b + j0;
  for (int i = 0; i < k; ++i) {
    __m512 av[MV];
    ALCAL_UNROLL for (int v = 0; v < MV; ++v) av[v] =
        v + 1 < MV ? _mm512_loadu_ps(ap + 16 * v) : _mm512_maskz_loadu_ps(last, ap + 16 * v);
    ALCAL_UNROLL for (int j = 0; j < NR; ++j) {
      const __m512 bj = _mm512_set1_ps(kColumns ? bp[j * ldb] : bp[j]);
      ALCAL_UNROLL for (int v = 0; v < MV; ++v) acc[v][j] = _mm512_fmadd_ps(av[v], bj, acc[v][j]);
    }
    ap += lda;
    bp += kColumns ? 1 : ldb;
  }
  // The epilogue reads a copy: indexing acc itself in a loop that is not unrolled would
  // keep acc in memory during the products (GCC then stores every accumulator each step).
  __m512 done[MV][NR];
  ALCAL_UNROLL for (int v = 0; v < MV; ++v) ALCAL_UNROLL for (int j = 0; j < NR; ++j) done[v][j] =
      acc[v][j];
  ALCAL_UNROLL for (int j = 0; j < NR; ++j) ALCAL_UNROLL for (int v = 0; v < MV; ++v) finish_vector(
      done[v][j], r + 16 * v, v + 1 < MV ? __mmask16(0xffff) : last, j0 + j, ldc, c, e);
}

template <int NR, bool kColumns>
void column_block(int m, long j0, int k, const float* a, long lda, const float* b, long ldb,
                  float* c, long ldc, const KernelEpilogue& e) {
  int r = 0;
  for (; r + 32 <= m; r += 32) tile<2, NR, kColumns>(r, 0xffff, j0, k, a, lda, b, ldb, c, ldc, e);
  const int left = m - r;
  if (left > 16)
    tile<2, NR, kColumns>(r, __mmask16((1u << (left - 16)) - 1), j0, k, a, lda, b, ldb, c, ldc, e);
  else if (left > 0)
    tile<1, NR, kColumns>(r, __mmask16((1u << left) - 1), j0, k, a, lda, b, ldb, c, ldc, e);
}

template <bool kColumns>
void gemm_tiles(int m, int n, int k, const float* a, long lda, const float* b, long ldb, float* c,
                long ldc, const KernelEpilogue& e) {
  constexpr int kNr = 12;
  long j = 0;
  for (; j + kNr <= n; j += kNr) column_block<kNr, kColumns>(m, j, k, a, lda, b, ldb, c, ldc, e);
  switch (n - j) {
#define ALCAL_TAIL(w)                                              \
  case w:                                                          \
    column_block<w, kColumns>(m, j, k, a, lda, b, ldb, c, ldc, e); \
    break;
    ALCAL_TAIL(1)
    ALCAL_TAIL(2)
    ALCAL_TAIL(3)
    ALCAL_TAIL(4)
    ALCAL_TAIL(5)
    ALCAL_TAIL(6)
    ALCAL_TAIL(7)
    ALCAL_TAIL(8)
    ALCAL_TAIL(9)
    ALCAL_TAIL(10)
    ALCAL_TAIL(11)
#undef ALCAL_TAIL
    default:
      break;
  }
}

// The transpose of a 16 × 16 block: rows of src (stride lds) become columns of dst.
// Unpacks within 128-bit lanes, then lane shuffles (the usual in-register transpose).
inline void transpose16(const float* src, long lds, float* dst, long ldd) {
  __m512 r[16], t[16];
  ALCAL_UNROLL for (int i = 0; i < 16; ++i) r[i] = _mm512_loadu_ps(src + i * lds);
  ALCAL_UNROLL for (int i = 0; i < 8; ++i) {
    t[2 * i] = _mm512_unpacklo_ps(r[2 * i], r[2 * i + 1]);
    t[2 * i + 1] = _mm512_unpackhi_ps(r[2 * i], r[2 * i + 1]);
  }
  ALCAL_UNROLL for (int i = 0; i < 4; ++i) {
    r[4 * i] = _mm512_shuffle_ps(t[4 * i], t[4 * i + 2], 0x44);
    r[4 * i + 1] = _mm512_shuffle_ps(t[4 * i], t[4 * i + 2], 0xee);
    r[4 * i + 2] = _mm512_shuffle_ps(t[4 * i + 1], t[4 * i + 3], 0x44);
    r[4 * i + 3] = _mm512_shuffle_ps(t[4 * i + 1], t[4 * i + 3], 0xee);
  }
  ALCAL_UNROLL for (int i = 0; i < 4; ++i) {
    t[i] = _mm512_shuffle_f32x4(r[i], r[4 + i], 0x88);
    t[4 + i] = _mm512_shuffle_f32x4(r[i], r[4 + i], 0xdd);
    t[8 + i] = _mm512_shuffle_f32x4(r[8 + i], r[12 + i], 0x88);
    t[12 + i] = _mm512_shuffle_f32x4(r[8 + i], r[12 + i], 0xdd);
  }
  ALCAL_UNROLL for (int i = 0; i < 4; ++i) {
    r[i] = _mm512_shuffle_f32x4(t[i], t[8 + i], 0x88);
    r[8 + i] = _mm512_shuffle_f32x4(t[i], t[8 + i], 0xdd);
    r[4 + i] = _mm512_shuffle_f32x4(t[4 + i], t[12 + i], 0x88);
    r[12 + i] = _mm512_shuffle_f32x4(t[4 + i], t[12 + i], 0xdd);
  }
  ALCAL_UNROLL for (int i = 0; i < 16; ++i) _mm512_storeu_ps(dst + i * ldd, r[i]);
}

}  // namespace

void gemm_avx512(int m, int n, int k, const float* a, long lda, const float* b, long b_inner,
                 long b_col, float* c, long ldc, const KernelEpilogue& e) {
  if (b_inner == 1) return gemm_tiles<true>(m, n, k, a, lda, b, b_col, c, ldc, e);
  gemm_tiles<false>(m, n, k, a, lda, b, b_inner, c, ldc, e);  // b_col == 1
}

int transpose_blocks_avx512(int rows, int cols, const float* src, long lds, float* dst, long ldd) {
  // src is column-major: 16 columns of 16 rows are the 16 "rows" of transpose16.
  for (int c0 = 0; c0 + 16 <= cols; c0 += 16)
    for (int r0 = 0; r0 + 16 <= rows; r0 += 16)
      transpose16(src + r0 + c0 * lds, lds, dst + c0 + r0 * ldd, ldd);
  return 16;
}

}  // namespace alcal::kernel_variants
