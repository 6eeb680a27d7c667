// The AVX2 variant of the micro-kernels: tiles of 16 rows (two vectors of 8 floats) by 6
// columns, 12 accumulators of the 16 registers. Compiled with -mavx2 -mfma. Every output
// is the same chain of fused multiply-adds, in the same order, as in the AVX-512 tiles,
// and the epilogue the same operations: the two variants give the same bits.
#include <immintrin.h>

#include "variants.hpp"

namespace alcal::kernel_variants {

namespace {

// Full unrolling of the loops over a tile's registers, so its accumulators stay in them.
#define ALCAL_UNROLL _Pragma("GCC unroll 8")

// The low 64 bits of a · b per 64-bit lane (AVX2 has no 64-bit product): from the 32-bit
// halves, a·b = lo·lo + ((hi_a·lo_b + lo_a·hi_b) << 32) modulo 2^64.
inline __m256i mullo64(__m256i a, __m256i b) {
  const __m256i low = _mm256_mul_epu32(a, b);
  const __m256i cross = _mm256_add_epi64(_mm256_mul_epu32(_mm256_srli_epi64(a, 32), b),
                                         _mm256_mul_epu32(a, _mm256_srli_epi64(b, 32)));
  return _mm256_add_epi64(low, _mm256_slli_epi64(cross, 32));
}

// splitmix64's finalizer on four 64-bit lanes (mix64 in core/rng.hpp).
inline __m256i mix64x4(__m256i z) {
  z = _mm256_add_epi64(z, _mm256_set1_epi64x(std::int64_t(0x9e3779b97f4a7c15ULL)));
  z = mullo64(_mm256_xor_si256(z, _mm256_srli_epi64(z, 30)),
              _mm256_set1_epi64x(std::int64_t(0xbf58476d1ce4e5b9ULL)));
  z = mullo64(_mm256_xor_si256(z, _mm256_srli_epi64(z, 27)),
              _mm256_set1_epi64x(std::int64_t(0x94d049bb133111ebULL)));
  return _mm256_xor_si256(z, _mm256_srli_epi64(z, 31));
}

// The lanes below `rows` set (all eight for a full vector).
inline __m256i lane_mask(int rows) {
  return _mm256_cmpgt_epi32(_mm256_set1_epi32(rows), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
}

// Rows r..r+7 of column j (lanes outside `rows` are neither read nor written).
inline void finish_vector(__m256 v, int r, __m256i rows, long j, long ldc, float* c,
                          const KernelEpilogue& e) {
  const long at = r + j * ldc;
  if (e.bias) v = _mm256_add_ps(v, _mm256_maskload_ps(e.bias + r, rows));
  if (e.multiply) v = _mm256_mul_ps(v, _mm256_maskload_ps(e.multiply + at, rows));
  if (e.relu) {
    const __m256 positive = _mm256_cmp_ps(v, _mm256_setzero_ps(), _CMP_GT_OQ);
    __m256 g;
    if (e.column_hash) {
      const __m256i pairs = _mm256_add_epi64(
          _mm256_set1_epi64x(std::int64_t(e.column_hash[j] + std::uint64_t(r / 2))),
          _mm256_setr_epi64x(0, 1, 2, 3));
      // Unsigned words >= threshold: max(w, t) == w (AVX2 compares only signed).
      const __m256i words = mix64x4(pairs);
      const __m256i kept =
          _mm256_cmpeq_epi32(_mm256_max_epu32(words, _mm256_set1_epi32(int(e.threshold))), words);
      g = _mm256_and_ps(_mm256_and_ps(_mm256_castsi256_ps(kept), positive),
                        _mm256_set1_ps(e.keep_scale));
      v = _mm256_mul_ps(v, g);
    } else {
      g = _mm256_and_ps(positive, _mm256_set1_ps(1.0f));
      v = _mm256_and_ps(positive, v);
    }
    if (e.deriv) _mm256_maskstore_ps(e.deriv + at, rows, g);
  }
  _mm256_maskstore_ps(c + at, rows, v);
}

// One tile: 8·MV rows from r (the last vector limited to `last_rows`) × NR columns from j0.
// b_inner == 1 (kColumns: B's columns contiguous) or b_col == 1 (B transposed).
template <int MV, int NR, bool kColumns, bool kFull>
inline void tile(int r, int last_rows, long j0, int k, const float* a, long lda, const float* b,
                 long ldb, float* c, long ldc, const KernelEpilogue& e) {
  const __m256i last = lane_mask(last_rows);
  __m256 acc[MV][NR];
  ALCAL_UNROLL for (int v = 0; v < MV; ++v) ALCAL_UNROLL for (int j = 0; j < NR; ++j) acc[v][j] =
      _mm256_setzero_ps();
  const float* ap = a + r;
  const float* bp = kColumns ? b + j0 * ldb : b + j0;
  for (int i = 0; i < k; ++i) {
    __m256 av[MV];
    ALCAL_UNROLL for (int v = 0; v < MV; ++v) av[v] =
        kFull || v + 1 < MV ? _mm256_loadu_ps(ap + 8 * v) : _mm256_maskload_ps(ap + 8 * v, last);
    ALCAL_UNROLL for (int j = 0; j < NR; ++j) {
      const __m256 bj = _mm256_broadcast_ss(kColumns ? bp + j * ldb : bp + j);
      ALCAL_UNROLL for (int v = 0; v < MV; ++v) acc[v][j] = _mm256_fmadd_ps(av[v], bj, acc[v][j]);
    }
    ap += lda;
    bp += kColumns ? 1 : ldb;
  }
  // The epilogue reads a copy, so that acc stays in registers during the products.
  __m256 done[MV][NR];
  ALCAL_UNROLL for (int v = 0; v < MV; ++v) ALCAL_UNROLL for (int j = 0; j < NR; ++j) done[v][j] =
      acc[v][j];
  const __m256i all = _mm256_set1_epi32(-1);
  ALCAL_UNROLL for (int j = 0; j < NR; ++j) ALCAL_UNROLL for (int v = 0; v < MV; ++v)
      finish_vector(done[v][j], r + 8 * v, kFull || v + 1 < MV ? all : last, j0 + j, ldc, c, e);
}

template <int NR, bool kColumns>
void column_block(int m, long j0, int k, const float* a, long lda, const float* b, long ldb,
                  float* c, long ldc, const KernelEpilogue& e) {
  int r = 0;
  for (; r + 16 <= m; r += 16) tile<2, NR, kColumns, true>(r, 8, j0, k, a, lda, b, ldb, c, ldc, e);
  const int left = m - r;
  if (left > 8)
    tile<2, NR, kColumns, false>(r, left - 8, j0, k, a, lda, b, ldb, c, ldc, e);
  else if (left > 0)
    tile<1, NR, kColumns, false>(r, left, j0, k, a, lda, b, ldb, c, ldc, e);
}

template <bool kColumns>
void gemm_tiles(int m, int n, int k, const float* a, long lda, const float* b, long ldb, float* c,
                long ldc, const KernelEpilogue& e) {
  constexpr int kNr = 6;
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
#undef ALCAL_TAIL
    default:
      break;
  }
}

// The transpose of an 8 × 8 block: rows of src (stride lds) become columns of dst.
inline void transpose8(const float* src, long lds, float* dst, long ldd) {
  __m256 r[8], t[8];
  ALCAL_UNROLL for (int i = 0; i < 8; ++i) r[i] = _mm256_loadu_ps(src + i * lds);
  ALCAL_UNROLL for (int i = 0; i < 4; ++i) {
    t[2 * i] = _mm256_unpacklo_ps(r[2 * i], r[2 * i + 1]);
    t[2 * i + 1] = _mm256_unpackhi_ps(r[2 * i], r[2 * i + 1]);
  }
  ALCAL_UNROLL for (int i = 0; i < 2; ++i) {
    r[4 * i] = _mm256_shuffle_ps(t[4 * i], t[4 * i + 2], 0x44);
    r[4 * i + 1] = _mm256_shuffle_ps(t[4 * i], t[4 * i + 2], 0xee);
    r[4 * i + 2] = _mm256_shuffle_ps(t[4 * i + 1], t[4 * i + 3], 0x44);
    r[4 * i + 3] = _mm256_shuffle_ps(t[4 * i + 1], t[4 * i + 3], 0xee);
  }
  ALCAL_UNROLL for (int i = 0; i < 4; ++i) {
    t[i] = _mm256_permute2f128_ps(r[i], r[4 + i], 0x20);
    t[4 + i] = _mm256_permute2f128_ps(r[i], r[4 + i], 0x31);
  }
  ALCAL_UNROLL for (int i = 0; i < 8; ++i) _mm256_storeu_ps(dst + i * ldd, t[i]);
}

}  // namespace

void gemm_avx2(int m, int n, int k, const float* a, long lda, const float* b, long b_inner,
               long b_col, float* c, long ldc, const KernelEpilogue& e) {
  if (b_inner == 1) return gemm_tiles<true>(m, n, k, a, lda, b, b_col, c, ldc, e);
  gemm_tiles<false>(m, n, k, a, lda, b, b_inner, c, ldc, e);  // b_col == 1
}

int transpose_blocks_avx2(int rows, int cols, const float* src, long lds, float* dst, long ldd) {
  // src is column-major: 8 columns of 8 rows are the 8 "rows" of transpose8.
  for (int c0 = 0; c0 + 8 <= cols; c0 += 8)
    for (int r0 = 0; r0 + 8 <= rows; r0 += 8)
      transpose8(src + r0 + c0 * lds, lds, dst + c0 + r0 * ldd, ldd);
  return 8;
}

}  // namespace alcal::kernel_variants
