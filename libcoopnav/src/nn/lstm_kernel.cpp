#include "nn/eigen_config.hpp"  // first: configures Eigen

// The fused LSTM. Cost is dominated by two families of GEMMs: the input projection of all steps
// at once (B*K x in) * (in x 4H), hoisted out of the recurrence, and one (B x H) * (H x 4H) GEMM
// per step. Gate nonlinearities run over contiguous runs of H floats (vectorised by Eigen).
// Backward keeps only the per-step dh GEMM inside the loop; the weight and input gradients are
// three large GEMMs over all steps afterwards. The GEMMs and the gate code of each step run on
// the kernels of this process (nn/isa.hpp); the loops, the biases and the sums stay here.
#include "nn/kernels.hpp"

namespace coopnav::nn::detail {

void LstmForward(const Matrix& x, Index steps, const Matrix& w_ih, const Matrix& w_hh,
                 const Matrix& b_ih, const Matrix& b_hh, LstmBuffers* buf, Matrix* h_last,
                 const float* packed_w_ih, const float* packed_w_hh) {
  const KernelTable& kernels = Kernels();
  const Index hidden = w_hh.cols();
  const Index g4 = 4 * hidden;
  const Index batch = x.rows() / steps;
  Matrix& gates = buf->gates;
  gates.resize(x.rows(), g4);
  // Input projection and both biases for every step in one GEMM.
  if (packed_w_ih) {
    COOPNAV_ASSERT(batch == 1 && x.rows() <= 16);
    kernels.gemm_rows_packed_t(x.rows(), g4, x.cols(), x.data(), x.outerStride(), packed_w_ih, gates.data(), g4);
  } else {
    Gemm(GemmOp::kNT, x, w_ih, &gates, false);
  }
  buf->scratch.resize(batch, g4);
  // The summed biases go through a buffer row: a row expression would be evaluated into a
  // heap temporary.
  buf->scratch.row(0) = b_ih.row(0) + b_hh.row(0);
  gates.rowwise() += buf->scratch.row(0);
  buf->cells.resize(x.rows(), hidden);
  buf->tanh_cells.resize(x.rows(), hidden);
  buf->h_prev.resize(x.rows(), hidden);
  h_last->resize(batch, hidden);
  for (Index b = 0; b < batch; ++b) buf->h_prev.row(b * steps).setZero();

  COOPNAV_ASSERT(packed_w_hh == nullptr || batch == 1);
  for (Index t = 0; t < steps; ++t) {
    // On the packed W_hh the product and the gate code run in one pass (below).
    const bool packed_step = t > 0 && packed_w_hh;
    if (t > 0 && !packed_step) {
      const ConstStridedMap h_t(buf->h_prev.data() + t * hidden, batch, hidden,
                                Eigen::OuterStride<>(steps * hidden));
      Gemm(GemmOp::kNT, h_t, w_hh, &buf->scratch, false);
    }
    const bool last = t + 1 == steps;
    LstmStepForward step;
    step.batch = batch;
    step.steps = steps;
    step.t = t;
    step.hidden = hidden;
    step.gates = gates.data();
    step.recurrent = t > 0 ? buf->scratch.data() : nullptr;
    step.cells = buf->cells.data();
    step.tanh_cells = buf->tanh_cells.data();
    step.h_next = last ? h_last->data() : buf->h_prev.data() + (t + 1) * hidden;
    step.h_next_stride = last ? hidden : steps * hidden;
    if (packed_step) {
      kernels.lstm_step_forward_packed(step, buf->h_prev.data() + t * hidden, packed_w_hh);
    } else {
      kernels.lstm_step_forward(step);
    }
  }
}

void LstmBackward(const Matrix& x, Index steps, const Matrix& w_ih, const Matrix& w_hh,
                  const Matrix& d_h_last, LstmBuffers* buf, Matrix* d_x, Matrix* d_w_ih,
                  Matrix* d_w_hh, Matrix* d_b_ih, Matrix* d_b_hh) {
  const KernelTable& kernels = Kernels();
  const Index hidden = w_hh.cols();
  const Index g4 = 4 * hidden;
  const Index batch = x.rows() / steps;
  Matrix& dh = buf->d_hidden;
  dh.resize(batch, hidden);
  dh = d_h_last;
  buf->d_cell.setZero(batch, hidden);
  buf->d_gates.resize(x.rows(), g4);

  for (Index t = steps - 1; t >= 0; --t) {
    LstmStepBackward step;
    step.batch = batch;
    step.steps = steps;
    step.t = t;
    step.hidden = hidden;
    step.gates = buf->gates.data();
    step.cells = buf->cells.data();
    step.tanh_cells = buf->tanh_cells.data();
    step.d_hidden = dh.data();
    step.d_cell = buf->d_cell.data();
    step.d_gates = buf->d_gates.data();
    kernels.lstm_step_backward(step);
    if (t > 0) {
      const ConstStridedMap dz_t(buf->d_gates.data() + t * g4, batch, g4, Eigen::OuterStride<>(steps * g4));
      Gemm(GemmOp::kNN, dz_t, w_hh, &dh, false);
    }
  }
  const Matrix& dz = buf->d_gates;
  if (d_w_ih) Gemm(GemmOp::kTN, dz, x, d_w_ih, true);
  if (d_x) Gemm(GemmOp::kNN, dz, w_ih, d_x, true);
  // h_prev is zero at t = 0, so one GEMM over all rows gives the sum over steps 1..K-1.
  if (d_w_hh) Gemm(GemmOp::kTN, dz, buf->h_prev, d_w_hh, true);
  if (d_b_ih) AddColumnSums(dz, d_b_ih);
  if (d_b_hh) AddColumnSums(dz, d_b_hh);
}

}  // namespace coopnav::nn::detail
