// The body of the dispatched kernels (nn/isa_kernels.hpp), compiled once per instruction set by
// isa_kernels_v3.cpp and isa_kernels_v4.cpp. The includer has included Eigen/Core (under the
// name `Eigen`, whatever namespace that is) and defines
//   COOPNAV_KERNEL_NS     the namespace of this copy (inside coopnav::nn::detail)
//   COOPNAV_KERNEL_CHUNK  0: the gate code runs over whole rows of H floats, exactly the
//                         expressions of the portable build before dispatch existed, so the
//                         portable kernels keep its numbers bit for bit;
//                         16: over fixed 16-float chunks (one AVX-512 register) and a scalar
//                         tail, so no element's arithmetic depends on where its buffer starts
//                         (Eigen peels a dynamic-length loop up to 64-byte alignment with scalar
//                         code, and exp in scalar code is std::exp, not the packet polynomial:
//                         results would depend on malloc, and differ between thread counts).
// No other header with inline code may be included here: anything the linker could merge with
// a portable copy would make AVX-512 instructions reachable from the portable path.
#include "nn/isa_kernels.hpp"

namespace coopnav::nn::detail::COOPNAV_KERNEL_NS {
namespace {

using Index = KernelIndex;
using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatrixMap = Eigen::Map<RowMatrix, 0, Eigen::OuterStride<>>;
using ConstMatrixMap = Eigen::Map<const RowMatrix, 0, Eigen::OuterStride<>>;
template <int N>
using Span = Eigen::Map<Eigen::Array<float, N, 1>>;
template <int N>
using ConstSpan = Eigen::Map<const Eigen::Array<float, N, 1>>;

template <typename A>
auto SigmoidOf(const A& z) {
  return (1.0f + (-z).exp()).inverse();
}

// Calls f.template operator()<N>(offset, length) over [0, n): one call of the whole length
// (N = Dynamic) when COOPNAV_KERNEL_CHUNK is 0, else fixed chunks and a dynamic tail shorter
// than a chunk (evaluated element by element by Eigen, whatever its alignment).
template <typename F>
void ForEachSpan(Index n, F&& f) {
  constexpr int kChunk = COOPNAV_KERNEL_CHUNK;
  if constexpr (kChunk == 0) {
    f.template operator()<Eigen::Dynamic>(0, n);
  } else {
    Index o = 0;
    for (; o + kChunk <= n; o += kChunk) f.template operator()<kChunk>(o, kChunk);
    if (o < n) f.template operator()<Eigen::Dynamic>(o, n - o);
  }
}

void Gemm(GemmOp op, Index m, Index n, Index k, const float* a, Index lda, const float* b, Index ldb, float* c,
          Index ldc, bool accumulate) {
#ifdef COOPNAV_KERNEL_FEW_ROWS
  // A copy may bring its own kernel for a layer applied to a few rows (batch-1 inference).
  if (op == GemmOp::kNT && m <= 16 && m > 0 && n > 0) {
    FewRowsTimesTransposed(m, n, k, a, lda, b, ldb, c, ldc, accumulate);
    return;
  }
  // Below m + n + k = 20 Eigen evaluates a product coefficient by coefficient, peeling the
  // result's rows up to the packet's alignment with scalar code: with 64-byte packets and a
  // 32-byte heap, the bits would depend on where the result starts. One fixed loop instead.
  if (m + n + k < 20) {
    for (Index i = 0; i < m; ++i) {
      for (Index j = 0; j < n; ++j) {
        float sum = 0.0f;
        for (Index q = 0; q < k; ++q) {
          const float x = op == GemmOp::kTN ? a[q * lda + i] : a[i * lda + q];
          const float y = op == GemmOp::kNT ? b[j * ldb + q] : b[q * ldb + j];
          sum = std::fma(x, y, sum);
        }
        c[i * ldc + j] = accumulate ? c[i * ldc + j] + sum : sum;
      }
    }
    return;
  }
#endif
  MatrixMap cm(c, m, n, Eigen::OuterStride<>(ldc));
  switch (op) {
    case GemmOp::kNN: {
      const ConstMatrixMap am(a, m, k, Eigen::OuterStride<>(lda)), bm(b, k, n, Eigen::OuterStride<>(ldb));
      if (accumulate) cm.noalias() += am * bm; else cm.noalias() = am * bm;
      break;
    }
    case GemmOp::kNT: {
      const ConstMatrixMap am(a, m, k, Eigen::OuterStride<>(lda)), bm(b, n, k, Eigen::OuterStride<>(ldb));
      if (accumulate) cm.noalias() += am * bm.transpose(); else cm.noalias() = am * bm.transpose();
      break;
    }
    case GemmOp::kTN: {
      const ConstMatrixMap am(a, k, m, Eigen::OuterStride<>(lda)), bm(b, k, n, Eigen::OuterStride<>(ldb));
      if (accumulate) cm.noalias() += am.transpose() * bm; else cm.noalias() = am.transpose() * bm;
      break;
    }
  }
}

// One time step of the fused LSTM's forward gate code (nn/lstm_kernel.cpp has the GEMMs).
struct GateForward {
  float* z;            // gate i of this row; f, g, o follow at +H, +2H, +3H
  const float* rec;    // the recurrent projection of this row (same layout), or null
  const float* c_prev; // c_{t-1} of this row, or null at t = 0
  float* c;
  float* tc;
  float* h;
  Index hidden;

  template <int N>
  void operator()(Index o, Index len) const {
    const Index hd = hidden;
    if (rec) {
      for (int q = 0; q < 4; ++q) Span<N>(z + q * hd + o, len) += ConstSpan<N>(rec + q * hd + o, len);
    }
    Span<N> zi(z + o, len), zf(z + hd + o, len), zg(z + 2 * hd + o, len), zo(z + 3 * hd + o, len);
    zi = SigmoidOf(zi);
    zf = SigmoidOf(zf);
    zg = zg.tanh();
    zo = SigmoidOf(zo);
    Span<N> cs(c + o, len);
    if (c_prev) {
      cs = zf * ConstSpan<N>(c_prev + o, len) + zi * zg;
    } else {
      cs = zi * zg;
    }
    Span<N> tcs(tc + o, len);
    tcs = cs.tanh();
    Span<N>(h + o, len) = zo * tcs;
  }
};

void LstmStepForwardImpl(const LstmStepForward& s) {
  const Index hidden = s.hidden, g4 = 4 * hidden;
  for (Index b = 0; b < s.batch; ++b) {
    const Index row = b * s.steps + s.t;
    const GateForward f{s.gates + row * g4,
                        s.recurrent ? s.recurrent + b * g4 : nullptr,
                        s.t > 0 ? s.cells + (row - 1) * hidden : nullptr,
                        s.cells + row * hidden,
                        s.tanh_cells + row * hidden,
                        s.h_next + b * s.h_next_stride,
                        hidden};
    ForEachSpan(hidden, f);
  }
}

struct GateBackward {
  const float* gate;    // activated i of this row; f, g, o at +H, +2H, +3H
  const float* c_prev;  // c_{t-1}, or null at t = 0
  const float* tc;
  const float* dh;
  float* dc;
  float* dz;  // same layout as gate
  Index hidden;

  template <int N>
  void operator()(Index o, Index len) const {
    const Index hd = hidden;
    const ConstSpan<N> i(gate + o, len), f(gate + hd + o, len), g(gate + 2 * hd + o, len), og(gate + 3 * hd + o, len);
    const ConstSpan<N> tcs(tc + o, len), dhb(dh + o, len);
    Span<N> dcs(dc + o, len);
    Span<N> dzi(dz + o, len), dzf(dz + hd + o, len), dzg(dz + 2 * hd + o, len), dzo(dz + 3 * hd + o, len);
    dcs += dhb * og * (1.0f - tcs.square());
    dzo = dhb * tcs * og * (1.0f - og);
    dzi = dcs * g * i * (1.0f - i);
    dzg = dcs * i * (1.0f - g.square());
    if (c_prev) {
      dzf = dcs * ConstSpan<N>(c_prev + o, len) * f * (1.0f - f);
    } else {
      dzf.setZero();  // c_{-1} = 0
    }
    dcs *= f;
  }
};

void LstmStepBackwardImpl(const LstmStepBackward& s) {
  const Index hidden = s.hidden, g4 = 4 * hidden;
  for (Index b = 0; b < s.batch; ++b) {
    const Index row = b * s.steps + s.t;
    const GateBackward f{s.gates + row * g4,
                         s.t > 0 ? s.cells + (row - 1) * hidden : nullptr,
                         s.tanh_cells + row * hidden,
                         s.d_hidden + b * hidden,
                         s.d_cell + b * hidden,
                         s.d_gates + row * g4,
                         hidden};
    ForEachSpan(hidden, f);
  }
}

#ifdef COOPNAV_KERNEL_FEW_ROWS
// A step t > 0 at batch 1 on the packed W_hh (KernelTable::lstm_step_forward_packed): when H is a
// multiple of 16, each block of 16 hidden units takes the four panels of the recurrent product it
// needs (gates i, f, g, o) and then its gate code, so the gate arithmetic runs while the next
// panels stream in from the L2 cache. Each element gets the operations of gemm_1xnt_packed
// followed by LstmStepForwardImpl: the same products and sums, and the same 16-float chunks of
// the gate code (ForEachSpan's). W_hh is packed with gate_panels = H / 16 when H is a multiple of
// 16, else without (LstmPackedGatePanels).
void LstmStepForwardPackedImpl(const LstmStepForward& s, const float* h_prev, const float* packed_w_hh) {
  const Index hidden = s.hidden, g4 = 4 * hidden;
  float* rec = const_cast<float*>(s.recurrent);  // the step's scratch: written here, then read as the input
  const GateForward f{s.gates + s.t * g4,
                      rec,
                      s.cells + (s.t - 1) * hidden,
                      s.cells + s.t * hidden,
                      s.tanh_cells + s.t * hidden,
                      s.h_next,
                      hidden};
  if (LstmPackedGatePanels(hidden) == 0) {
    OneRowTimesPacked(g4, hidden, h_prev, packed_w_hh, rec);
    ForEachSpan(hidden, f);
    return;
  }
  for (Index o = 0; o < hidden; o += 16) {
    // W_hh packed with gate_panels = H / 16: the four panels of this block at slots 4 (o / 16) + q.
    for (Index q = 0; q < 4; ++q) OneRowTimesPackedPanel(hidden, h_prev, packed_w_hh, 4 * (o / 16) + q, 16, rec + q * hidden + o);
    f.template operator()<16>(o, 16);
  }
}
#endif

}  // namespace

#ifdef COOPNAV_KERNEL_FEW_ROWS
const KernelTable kTable = {COOPNAV_KERNEL_ISA_NAME, &Gemm, &LstmStepForwardImpl, &LstmStepBackwardImpl,
                            &PackedFloats, &PackTransposed, &OneRowTimesPacked, &LstmStepForwardPackedImpl,
                            &PackedTransposedFloats, &PackTransposedPanels, &FewRowsTimesPackedPanels};
#else
const KernelTable kTable = {COOPNAV_KERNEL_ISA_NAME, &Gemm, &LstmStepForwardImpl, &LstmStepBackwardImpl,
                            nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr};
#endif

}  // namespace coopnav::nn::detail::COOPNAV_KERNEL_NS
