// The AVX-512 kernels' product of a few rows by a transposed weight, C (m x n) = A (m x k) B^T
// with B (n x k) row-major and m <= 16: every layer at batch 1, i.e. acting and the batch-1
// inference of coopnav-bench nn (one window: the LSTM's input projection has m = K rows, its
// recurrence and the heads m = 1). Eigen packs B (the whole weight) before every such product
// and, at m = 1, runs a GEMV that reduces each dot product across a register on its own; at
// these sizes the packing and the reductions cost as much as the FMAs. Here rows of A and B are
// read in place, 16 dot products at a time go to 16 accumulators, and one transpose-and-add tree
// turns those into 16 sums.
//
// A fixed order of operations, unaligned loads and zero-filled masked loads for the tails: the
// bits do not depend on where the buffers start. Included by isa_kernels_v4.cpp only (the
// intrinsics are always inlined, so nothing here can be shared with the portable code).
#pragma once

#include <immintrin.h>

#include <cstddef>

namespace coopnav::nn::detail::isa_v4 {
namespace {

// Lane j of the result is the sum of the 16 lanes of r[j].
inline __m512 SumEachOf16(const __m512 r[16]) {
  // Pairs of registers: per 128-bit lane L, [a0+a2, b0+b2, a1+a3, b1+b3] of that lane.
  __m512 s2[8];
#pragma GCC unroll 8
  for (int i = 0; i < 8; ++i) {
    s2[i] = _mm512_add_ps(_mm512_unpacklo_ps(r[2 * i], r[2 * i + 1]), _mm512_unpackhi_ps(r[2 * i], r[2 * i + 1]));
  }
  // Quads: per 128-bit lane, the lane sums of registers 4i..4i+3, in order.
  __m512 s4[4];
#pragma GCC unroll 4
  for (int i = 0; i < 4; ++i) {
    const __m512d x = _mm512_castps_pd(s2[2 * i]), y = _mm512_castps_pd(s2[2 * i + 1]);
    s4[i] = _mm512_add_ps(_mm512_castpd_ps(_mm512_unpacklo_pd(x, y)), _mm512_castpd_ps(_mm512_unpackhi_pd(x, y)));
  }
  // Across the 128-bit lanes: a = [0-3 lanes 0+1, 0-3 lanes 2+3, 4-7 lanes 0+1, 4-7 lanes 2+3],
  // b the same for 8-15; then [0-3, 4-7, 8-11, 12-15] in order.
  const __m512 a = _mm512_add_ps(_mm512_shuffle_f32x4(s4[0], s4[1], 0x88), _mm512_shuffle_f32x4(s4[0], s4[1], 0xDD));
  const __m512 b = _mm512_add_ps(_mm512_shuffle_f32x4(s4[2], s4[3], 0x88), _mm512_shuffle_f32x4(s4[2], s4[3], 0xDD));
  return _mm512_add_ps(_mm512_shuffle_f32x4(a, b, 0x88), _mm512_shuffle_f32x4(a, b, 0xDD));
}

inline __mmask16 FirstLanes(std::ptrdiff_t count) {
  return static_cast<__mmask16>(count >= 16 ? 0xFFFFu : (1u << count) - 1u);
}

// 16 dot products of length k, acc[r] = sum over k of x_r * y_r in 16 lanes: rows x_r = x[r] and
// y_r = y[r] (pointers), chunks of 16 and a masked tail.
template <typename Rows>
inline void Dots16(std::ptrdiff_t k, const Rows& rows, __m512 acc[16]) {
#pragma GCC unroll 16
  for (int r = 0; r < 16; ++r) acc[r] = _mm512_setzero_ps();
  const std::ptrdiff_t full = k / 16;
  for (std::ptrdiff_t q = 0; q < full; ++q) rows.Chunk(16 * q, 0xFFFF, acc);
  if (k % 16) rows.Chunk(16 * full, FirstLanes(k % 16), acc);
}

// One row of A against 16 consecutive rows of B (row r at b + r * ldb: offsets the compiler
// keeps in a few registers once the loop over r is unrolled).
struct OneBySixteen {
  const float* a;
  const float* b;  // row j0 of B
  std::ptrdiff_t ldb;
  void Chunk(std::ptrdiff_t q, __mmask16 mask, __m512 acc[16]) const {
    const __m512 x = _mm512_maskz_loadu_ps(mask, a + q);
    const float* p = b + q;
#pragma GCC unroll 16
    for (int r = 0; r < 16; ++r) acc[r] = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(mask, p + r * ldb), x, acc[r]);
  }
};

// The same for the last rows < 16 of B: row r < rows, and the last row again past it.
struct OneByFew {
  const float* a;
  const float* b;
  std::ptrdiff_t ldb, rows;
  void Chunk(std::ptrdiff_t q, __mmask16 mask, __m512 acc[16]) const {
    const __m512 x = _mm512_maskz_loadu_ps(mask, a + q);
#pragma GCC unroll 16
    for (int r = 0; r < 16; ++r) {
      const float* row = b + (r < rows ? r : rows - 1) * ldb;
      acc[r] = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(mask, row + q), x, acc[r]);
    }
  }
};

// Four rows of A against four rows of B: acc[4 i + j] is row i of A with row j of B.
struct FourByFour {
  const float* a[4];
  const float* b[4];
  void Chunk(std::ptrdiff_t q, __mmask16 mask, __m512 acc[16]) const {
    __m512 x[4], y[4];
#pragma GCC unroll 4
    for (int i = 0; i < 4; ++i) x[i] = _mm512_maskz_loadu_ps(mask, a[i] + q);
#pragma GCC unroll 4
    for (int j = 0; j < 4; ++j) y[j] = _mm512_maskz_loadu_ps(mask, b[j] + q);
#pragma GCC unroll 4
    for (int i = 0; i < 4; ++i) {
#pragma GCC unroll 4
      for (int j = 0; j < 4; ++j) acc[4 * i + j] = _mm512_fmadd_ps(x[i], y[j], acc[4 * i + j]);
    }
  }
};

// C (m x n) (+)= A (m x k) B^T, B (n x k); rows past the ends repeat the last one (their sums are
// not stored).
inline void FewRowsTimesTransposed(std::ptrdiff_t m, std::ptrdiff_t n, std::ptrdiff_t k, const float* a,
                                   std::ptrdiff_t lda, const float* b, std::ptrdiff_t ldb, float* c, std::ptrdiff_t ldc,
                                   bool accumulate) {
  // (Each path has its own accumulators, indexed by constants only, so they stay in registers.)
  if (m == 1) {
    for (std::ptrdiff_t j0 = 0; j0 < n; j0 += 16) {
      const std::ptrdiff_t rows = n - j0 < 16 ? n - j0 : 16;
      __m512 acc[16];
      if (rows == 16) {
        Dots16(k, OneBySixteen{a, b + j0 * ldb, ldb}, acc);
      } else {
        Dots16(k, OneByFew{a, b + j0 * ldb, ldb, rows}, acc);
      }
      const __mmask16 out = FirstLanes(rows);
      __m512 sums = SumEachOf16(acc);
      if (accumulate) sums = _mm512_add_ps(_mm512_maskz_loadu_ps(out, c + j0), sums);
      _mm512_mask_storeu_ps(c + j0, out, sums);
    }
    return;
  }
  // B outer: each block of four of its rows is read from the L2 cache once and from L1 by every
  // block of A's rows (A, at most 16 rows, stays in L1).
  for (std::ptrdiff_t j0 = 0; j0 < n; j0 += 4) {
    const std::ptrdiff_t nj = n - j0 < 4 ? n - j0 : 4;
    for (std::ptrdiff_t i0 = 0; i0 < m; i0 += 4) {
      const std::ptrdiff_t ni = m - i0 < 4 ? m - i0 : 4;
      __m512 acc[16];
      FourByFour block;
#pragma GCC unroll 4
      for (int i = 0; i < 4; ++i) block.a[i] = a + (i0 + (i < ni ? i : ni - 1)) * lda;
#pragma GCC unroll 4
      for (int j = 0; j < 4; ++j) block.b[j] = b + (j0 + (j < nj ? j : nj - 1)) * ldb;
      Dots16(k, block, acc);
      const __m512 sums = SumEachOf16(acc);  // lane 4 i + j: C(i0 + i, j0 + j)
      const __mmask16 out = FirstLanes(nj);
      for (std::ptrdiff_t i = 0; i < ni; ++i) {
        float* row = c + (i0 + i) * ldc + j0;
        // Lanes 4i..4i+3 moved down to 0..3.
        __m512 part = _mm512_castps128_ps512(_mm512_extractf32x4_ps(sums, 0));
        switch (i) {
          case 1: part = _mm512_castps128_ps512(_mm512_extractf32x4_ps(sums, 1)); break;
          case 2: part = _mm512_castps128_ps512(_mm512_extractf32x4_ps(sums, 2)); break;
          case 3: part = _mm512_castps128_ps512(_mm512_extractf32x4_ps(sums, 3)); break;
          default: break;
        }
        if (accumulate) part = _mm512_add_ps(_mm512_maskz_loadu_ps(out, row), part);
        _mm512_mask_storeu_ps(row, out, part);
      }
    }
  }
}

// The batch-1 recurrence (one row of A against the whole W_hh, every step of the LSTM) reads B
// 16 rows at a time in chunks of 16 floats: 16 streams 512 bytes apart, each load split across
// two cache lines when B is not 64-byte aligned (Eigen aligns to 32). A copy in that reading
// order, 64-byte aligned, turns them into one aligned stream from the L2 cache: panel p (rows
// 16p..16p+15), chunk q (floats 16q..16q+15) of row r at packed + (p * chunks + q) * 256 + 16 r,
// zero where B has no row or column. The arithmetic is OneBySixteen's: the same products, added
// to the same accumulators in the same order, and the same SumEachOf16.
inline std::ptrdiff_t PackedFloats(std::ptrdiff_t n, std::ptrdiff_t k) { return (n + 15) / 16 * ((k + 15) / 16) * 256; }

inline void PackTransposed(std::ptrdiff_t n, std::ptrdiff_t k, const float* b, std::ptrdiff_t ldb, float* packed) {
  const std::ptrdiff_t chunks = (k + 15) / 16;
  for (std::ptrdiff_t p = 0; p < (n + 15) / 16; ++p) {
    for (std::ptrdiff_t q = 0; q < chunks; ++q) {
      const __mmask16 mask = FirstLanes(k - 16 * q);
      float* out = packed + (p * chunks + q) * 256;
      for (std::ptrdiff_t r = 0; r < 16; ++r) {
        const std::ptrdiff_t row = 16 * p + r;
        const __m512 v = row < n ? _mm512_maskz_loadu_ps(mask, b + row * ldb + 16 * q) : _mm512_setzero_ps();
        _mm512_store_ps(out + 16 * r, v);
      }
    }
  }
}

inline void OneRowTimesPacked(std::ptrdiff_t n, std::ptrdiff_t k, const float* a, const float* packed, float* c) {
  const std::ptrdiff_t chunks = (k + 15) / 16;
  for (std::ptrdiff_t j0 = 0; j0 < n; j0 += 16) {
    const float* panel = packed + (j0 / 16) * chunks * 256;
    __m512 acc[16];
#pragma GCC unroll 16
    for (int r = 0; r < 16; ++r) acc[r] = _mm512_setzero_ps();
    for (std::ptrdiff_t q = 0; q < chunks; ++q) {
      // Past k, A's lanes are zero (as in Dots16's masked tail) and so are the packed ones.
      const __m512 x = _mm512_maskz_loadu_ps(FirstLanes(k - 16 * q), a + 16 * q);
      const float* p = panel + q * 256;
#pragma GCC unroll 16
      for (int r = 0; r < 16; ++r) acc[r] = _mm512_fmadd_ps(_mm512_load_ps(p + 16 * r), x, acc[r]);
    }
    const std::ptrdiff_t rows = n - j0 < 16 ? n - j0 : 16;
    _mm512_mask_storeu_ps(c + j0, FirstLanes(rows), SumEachOf16(acc));
  }
}

}  // namespace
}  // namespace coopnav::nn::detail::isa_v4
