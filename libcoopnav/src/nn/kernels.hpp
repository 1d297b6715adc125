// Numerical kernels shared by the tape ops and the no-tape inference paths, so both compute the
// same numbers in the same order (the inference path is tested against the tape path).
#pragma once

#include <Eigen/Core>

#include "coopnav/core/error.hpp"
#include "coopnav/nn/tape.hpp"
#include "nn/isa.hpp"

namespace coopnav::nn::detail {

using ArrayMap = Eigen::Map<Eigen::ArrayXf>;
using ConstArrayMap = Eigen::Map<const Eigen::ArrayXf>;
// Every `stride`-th row of a row-major matrix: one time step of a batch-major sequence.
using StridedMap = Eigen::Map<Matrix, 0, Eigen::OuterStride<>>;
using ConstStridedMap = Eigen::Map<const Matrix, 0, Eigen::OuterStride<>>;

// A row-major operand of a dispatched GEMM: a Matrix, a Map or a block of one (unit inner stride).
struct GemmOperand {
  template <typename M>
  GemmOperand(const M& m)  // NOLINT(google-explicit-constructor): views, as Eigen::Ref does
      : data(m.data()), rows(m.rows()), cols(m.cols()), ld(m.outerStride()) {
    static_assert(static_cast<int>(M::IsRowMajor), "GemmOperand: row-major operands only");
    COOPNAV_ASSERT(m.innerStride() == 1);
  }
  const float* data;
  Index rows, cols, ld;
};

// *c = op(a) op(b), or *c += op(a) op(b) when `accumulate`, on the kernels of this process
// (nn/isa.hpp). `c` must already have the product's shape.
template <typename C>
void Gemm(GemmOp op, GemmOperand a, GemmOperand b, C* c, bool accumulate) {
  static_assert(static_cast<int>(C::IsRowMajor), "Gemm: row-major result only");
  const Index k = op == GemmOp::kTN ? a.rows : a.cols;
  COOPNAV_ASSERT(c->rows() == (op == GemmOp::kTN ? a.cols : a.rows));
  COOPNAV_ASSERT(c->cols() == (op == GemmOp::kNT ? b.rows : b.cols));
  COOPNAV_ASSERT(k == (op == GemmOp::kNT ? b.cols : b.rows));
  Kernels().gemm(op, c->rows(), c->cols(), k, a.data, a.ld, b.data, b.ld, c->data(), c->outerStride(), accumulate);
}

// out = x W^T + b (b is 1 x out). `out` is resized only if its shape differs.
inline void AffineForward(const Matrix& x, const Matrix& w, const Matrix& b, Matrix* out) {
  out->resize(x.rows(), w.rows());
  Gemm(GemmOp::kNT, x, w, out, false);
  out->rowwise() += b.row(0);
}

// out (1 x cols) += column sums of m, row by row so the reads are contiguous.
inline void AddColumnSums(const Matrix& m, Matrix* out) {
  auto acc = out->row(0);
  for (Index r = 0; r < m.rows(); ++r) acc += m.row(r);
}

inline void ReluInPlace(Matrix* m) { m->array() = m->array().max(0.0f); }

// Row-wise softmax of `x` into `y` (max subtracted first, so large logits do not overflow).
inline void SoftmaxRows(const Matrix& x, Matrix* y) {
  y->resize(x.rows(), x.cols());
  for (Index r = 0; r < x.rows(); ++r) {
    const float m = x.row(r).maxCoeff();
    y->row(r).array() = (x.row(r).array() - m).exp();
    y->row(r) /= y->row(r).sum();
  }
}

// The buffers of a fused LSTM pass, owned by a tape node or an inference workspace and kept
// between steps so steady state does not allocate. All are batch-major (row b*steps + t).
struct LstmBuffers {
  Matrix& gates;       // (B*K x 4H) activated gates i, f, g, o of every step
  Matrix& cells;       // (B*K x H) cell state c_t
  Matrix& tanh_cells;  // (B*K x H) tanh(c_t)
  Matrix& h_prev;      // (B*K x H) hidden state entering step t (zero at t = 0)
  Matrix& scratch;     // (B x 4H) recurrent projection of one step
  Matrix& d_hidden;    // (B x H) backward only (its own buffer: a shared one would be resized twice a step)
  Matrix& d_cell;      // (B x H) backward only
  Matrix& d_gates;     // (B*K x 4H) backward only: gradients of the gate pre-activations
};

// Views eight consecutive matrices (a node's aux array) as LSTM buffers.
inline constexpr int kLstmBufferCount = 8;
inline LstmBuffers LstmBuffersOf(Matrix* m) { return LstmBuffers{m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7]}; }

// Forward pass over `steps` steps; writes the last hidden state (B x H) to `h_last`.
// At batch 1 only, the copies of Lstm::Infer (the same numbers as w_ih and w_hh), or null:
// `packed_w_ih` W_ih in KernelTable::pack_t's layout (steps <= 16), `packed_w_hh` W_hh in
// pack_nt's with LstmPackedGatePanels(H).
void LstmForward(const Matrix& x, Index steps, const Matrix& w_ih, const Matrix& w_hh,
                 const Matrix& b_ih, const Matrix& b_hh, LstmBuffers* buffers, Matrix* h_last,
                 const float* packed_w_ih = nullptr, const float* packed_w_hh = nullptr);

// Backward pass from d loss / d h_last. Each output pointer may be null (input needs no
// gradient); the others are accumulated into (+=).
void LstmBackward(const Matrix& x, Index steps, const Matrix& w_ih, const Matrix& w_hh,
                  const Matrix& d_h_last, LstmBuffers* buffers, Matrix* d_x, Matrix* d_w_ih,
                  Matrix* d_w_hh, Matrix* d_b_ih, Matrix* d_b_hh);

}  // namespace coopnav::nn::detail
