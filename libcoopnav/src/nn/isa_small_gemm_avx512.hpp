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

//
// With `gate_panels` > 0 (n = 4 * 16 * gate_panels: the LSTM's W_hh, H = 16 * gate_panels) the
// panels are stored in the order the fused LSTM step reads them, panel p of gate p / gate_panels
// at slot 4 * (p % gate_panels) + p / gate_panels: the four gates of hidden units 16j..16j+15
// side by side, so that step too reads one sequential stream.
inline void PackTransposed(std::ptrdiff_t n, std::ptrdiff_t k, const float* b, std::ptrdiff_t ldb,
                           std::ptrdiff_t gate_panels, float* packed) {
  const std::ptrdiff_t chunks = (k + 15) / 16;
  for (std::ptrdiff_t p = 0; p < (n + 15) / 16; ++p) {
    const std::ptrdiff_t slot = gate_panels > 0 ? 4 * (p % gate_panels) + p / gate_panels : p;
    for (std::ptrdiff_t q = 0; q < chunks; ++q) {
      const __mmask16 mask = FirstLanes(k - 16 * q);
      float* out = packed + (slot * chunks + q) * 256;
      for (std::ptrdiff_t r = 0; r < 16; ++r) {
        const std::ptrdiff_t row = 16 * p + r;
        const __m512 v = row < n ? _mm512_maskz_loadu_ps(mask, b + row * ldb + 16 * q) : _mm512_setzero_ps();
        _mm512_store_ps(out + 16 * r, v);
      }
    }
  }
}

// c[0..rows) = a (1 x k) times the panel at `slot` of the packed B (slot p: outputs
// 16p..16p+rows-1 when packed without gate_panels).
__attribute__((always_inline)) inline void OneRowTimesPackedPanel(std::ptrdiff_t k, const float* a, const float* packed, std::ptrdiff_t slot,
                                                                   std::ptrdiff_t rows, float* c) {
  const std::ptrdiff_t chunks = (k + 15) / 16;
  const float* panel = packed + slot * chunks * 256;
  __m512 acc[16];
#pragma GCC unroll 16
  for (int r = 0; r < 16; ++r) acc[r] = _mm512_setzero_ps();
  for (std::ptrdiff_t q = 0; q < chunks; ++q) {
    // Past k, A's lanes are zero (as in Dots16's masked tail) and so are the packed ones.
    const __m512 x = _mm512_maskz_loadu_ps(FirstLanes(k - 16 * q), a + 16 * q);
    const float* w = panel + q * 256;
#pragma GCC unroll 16
    for (int r = 0; r < 16; ++r) acc[r] = _mm512_fmadd_ps(_mm512_load_ps(w + 16 * r), x, acc[r]);
  }
  _mm512_mask_storeu_ps(c, FirstLanes(rows), SumEachOf16(acc));
}

// B packed without gate_panels.
inline void OneRowTimesPacked(std::ptrdiff_t n, std::ptrdiff_t k, const float* a, const float* packed, float* c) {
  for (std::ptrdiff_t j0 = 0; j0 < n; j0 += 16) {
    OneRowTimesPackedPanel(k, a, packed, j0 / 16, n - j0 < 16 ? n - j0 : 16, c + j0);
  }
}

// The batch-1 input projection (K <= 16 rows of A against the whole W_ih) on a copy of B in
// transposed panels: panel p holds B^T's columns 16p..16p+15, row kk (16 floats: B(16p + jj, kk))
// at packed + (p * k + kk) * 16, zero where B has no row. Here one register holds one of the 16
// lane accumulators of FewRowsTimesTransposed for 16 outputs at once: lane chain l of output j
// is fma(A(i, 16q + l), B(j, 16q + l), .) over q = 0, 1, ... (zeros past k, as the masked tail
// loads give), from zero, exactly as there; then the same tree, ((a0 + a2) + (a1 + a3)) per quad
// of lanes and (Q0 + Q1) + (Q2 + Q3) (SumEachOf16), here as plain vertical adds. The same
// numbers, without SumEachOf16's 30 shuffles per 16 outputs, and with B read from L1 in aligned
// 64-byte rows.
inline std::ptrdiff_t PackedTransposedFloats(std::ptrdiff_t n, std::ptrdiff_t k) { return (n + 15) / 16 * k * 16; }

// out + 16 c (c = 0..15) = column c of the 16 x 16 block whose rows are r[0..15].
inline void StoreTransposed16(const __m512 r[16], float* out) {
  __m512 t[16], u[16];
#pragma GCC unroll 8
  for (int i = 0; i < 8; ++i) {  // per 128-bit lane L: [r2i(4L), r2i+1(4L), r2i(4L+1), r2i+1(4L+1)], and 4L+2, 4L+3
    t[2 * i] = _mm512_unpacklo_ps(r[2 * i], r[2 * i + 1]);
    t[2 * i + 1] = _mm512_unpackhi_ps(r[2 * i], r[2 * i + 1]);
  }
#pragma GCC unroll 4
  for (int i = 0; i < 4; ++i) {  // u[4i + m], 128-bit lane L: column 4L + m of rows 4i..4i+3
    const __m512d a = _mm512_castps_pd(t[4 * i]), b = _mm512_castps_pd(t[4 * i + 2]);
    const __m512d c = _mm512_castps_pd(t[4 * i + 1]), d = _mm512_castps_pd(t[4 * i + 3]);
    u[4 * i] = _mm512_castpd_ps(_mm512_unpacklo_pd(a, b));
    u[4 * i + 1] = _mm512_castpd_ps(_mm512_unpackhi_pd(a, b));
    u[4 * i + 2] = _mm512_castpd_ps(_mm512_unpacklo_pd(c, d));
    u[4 * i + 3] = _mm512_castpd_ps(_mm512_unpackhi_pd(c, d));
  }
#pragma GCC unroll 4
  for (int m = 0; m < 4; ++m) {  // column 4L + m = the lanes L of u[m], u[4 + m], u[8 + m], u[12 + m]
    const __m512 w0 = _mm512_shuffle_f32x4(u[m], u[4 + m], 0x88), w1 = _mm512_shuffle_f32x4(u[m], u[4 + m], 0xDD);
    const __m512 w2 = _mm512_shuffle_f32x4(u[8 + m], u[12 + m], 0x88), w3 = _mm512_shuffle_f32x4(u[8 + m], u[12 + m], 0xDD);
    _mm512_store_ps(out + 16 * m, _mm512_shuffle_f32x4(w0, w2, 0x88));
    _mm512_store_ps(out + 16 * (4 + m), _mm512_shuffle_f32x4(w1, w3, 0x88));
    _mm512_store_ps(out + 16 * (8 + m), _mm512_shuffle_f32x4(w0, w2, 0xDD));
    _mm512_store_ps(out + 16 * (12 + m), _mm512_shuffle_f32x4(w1, w3, 0xDD));
  }
}

// Refilled whenever the weight changes (every acting call after an update, in training), so it
// must cost about what it saves: 16 x 16 blocks transposed in registers, element by element only
// at the edges.
inline void PackTransposedPanels(std::ptrdiff_t n, std::ptrdiff_t k, const float* b, std::ptrdiff_t ldb, float* packed) {
  for (std::ptrdiff_t p = 0; p < (n + 15) / 16; ++p) {
    std::ptrdiff_t kk = 0;
    if (16 * p + 16 <= n) {
      for (; kk + 16 <= k; kk += 16) {
        __m512 r[16];
#pragma GCC unroll 16
        for (int jj = 0; jj < 16; ++jj) r[jj] = _mm512_loadu_ps(b + (16 * p + jj) * ldb + kk);
        StoreTransposed16(r, packed + (p * k + kk) * 16);
      }
    }
    for (; kk < k; ++kk) {
      float* out = packed + (p * k + kk) * 16;
      for (std::ptrdiff_t jj = 0; jj < 16; ++jj) {
        const std::ptrdiff_t row = 16 * p + jj;
        out[jj] = row < n ? b[row * ldb + kk] : 0.0f;
      }
    }
  }
}

// C (m x n) = A (m x k) B^T, m <= 16, B in transposed panels (PackTransposedPanels); the bits of
// FewRowsTimesTransposed(m, n, k, ..., accumulate = false).
inline void FewRowsTimesPackedPanels(std::ptrdiff_t m, std::ptrdiff_t n, std::ptrdiff_t k, const float* a,
                                     std::ptrdiff_t lda, const float* packed, float* c, std::ptrdiff_t ldc) {
  const std::ptrdiff_t chunks = (k + 15) / 16;
  for (std::ptrdiff_t j0 = 0; j0 < n; j0 += 16) {
    const float* panel = packed + (j0 / 16) * k * 16;
    const __mmask16 out = FirstLanes(n - j0);
    for (std::ptrdiff_t i0 = 0; i0 < m; i0 += 4) {
      const std::ptrdiff_t ni = m - i0 < 4 ? m - i0 : 4;
      const float* ar[4];
#pragma GCC unroll 4
      for (int i = 0; i < 4; ++i) ar[i] = a + (i0 + (i < ni ? i : ni - 1)) * lda;
      __m512 half[2][4];  // per row: Q0 + Q1, Q2 + Q3
#pragma GCC unroll 4
      for (int g = 0; g < 4; ++g) {  // lanes 4g..4g+3 of every chunk
        __m512 acc[4][4];
#pragma GCC unroll 4
        for (int i = 0; i < 4; ++i) {
#pragma GCC unroll 4
          for (int l = 0; l < 4; ++l) acc[i][l] = _mm512_setzero_ps();
        }
        for (std::ptrdiff_t q = 0; q < chunks; ++q) {
#pragma GCC unroll 4
          for (int l = 0; l < 4; ++l) {
            const std::ptrdiff_t kk = 16 * q + 4 * g + l;
            if (kk < k) {
              const __m512 w = _mm512_load_ps(panel + kk * 16);
#pragma GCC unroll 4
              for (int i = 0; i < 4; ++i) acc[i][l] = _mm512_fmadd_ps(w, _mm512_set1_ps(ar[i][kk]), acc[i][l]);
            } else {
              const __m512 zero = _mm512_setzero_ps();  // the masked tail: 0 * 0 added, as there
#pragma GCC unroll 4
              for (int i = 0; i < 4; ++i) acc[i][l] = _mm512_fmadd_ps(zero, zero, acc[i][l]);
            }
          }
        }
#pragma GCC unroll 4
        for (int i = 0; i < 4; ++i) {
          const __m512 quad = _mm512_add_ps(_mm512_add_ps(acc[i][0], acc[i][2]), _mm512_add_ps(acc[i][1], acc[i][3]));
          if (g % 2 == 0) {
            half[g / 2][i] = quad;
          } else {
            half[g / 2][i] = _mm512_add_ps(half[g / 2][i], quad);
          }
        }
      }
#pragma GCC unroll 4
      for (int i = 0; i < 4; ++i) {
        if (i < ni) _mm512_mask_storeu_ps(c + (i0 + i) * ldc + j0, out, _mm512_add_ps(half[0][i], half[1][i]));
      }
    }
  }
}

}  // namespace
}  // namespace coopnav::nn::detail::isa_v4
