#include "nn/eigen_config.hpp"  // first: configures Eigen

// The fused LSTM. Cost is dominated by two families of GEMMs: the input projection of all steps
// at once (B*K x in) * (in x 4H), hoisted out of the recurrence, and one (B x H) * (H x 4H) GEMM
// per step. Gate nonlinearities run over contiguous runs of H floats (vectorised by Eigen).
// Backward keeps only the per-step dh GEMM inside the loop; the weight and input gradients are
// three large GEMMs over all steps afterwards.
#include "nn/kernels.hpp"

namespace coopnav::nn::detail {
namespace {

template <typename A>
auto SigmoidOf(const A& z) {
  return (1.0f + (-z).exp()).inverse();
}

}  // namespace

void LstmForward(const Matrix& x, Index steps, const Matrix& w_ih, const Matrix& w_hh,
                 const Matrix& b_ih, const Matrix& b_hh, LstmBuffers* buf, Matrix* h_last) {
  const Index hidden = w_hh.cols();
  const Index g4 = 4 * hidden;
  const Index batch = x.rows() / steps;
  Matrix& gates = buf->gates;
  gates.resize(x.rows(), g4);
  // Input projection and both biases for every step in one GEMM.
  gates.noalias() = x * w_ih.transpose();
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

  for (Index t = 0; t < steps; ++t) {
    if (t > 0) {
      const ConstStridedMap h_t(buf->h_prev.data() + t * hidden, batch, hidden,
                                Eigen::OuterStride<>(steps * hidden));
      buf->scratch.noalias() = h_t * w_hh.transpose();
    }
    for (Index b = 0; b < batch; ++b) {
      const Index row = b * steps + t;
      float* z = gates.data() + row * g4;
      if (t > 0) ArrayMap(z, g4) += ConstArrayMap(buf->scratch.data() + b * g4, g4);
      ArrayMap zi(z, hidden), zf(z + hidden, hidden), zg(z + 2 * hidden, hidden), zo(z + 3 * hidden, hidden);
      zi = SigmoidOf(zi);
      zf = SigmoidOf(zf);
      zg = zg.tanh();
      zo = SigmoidOf(zo);
      ArrayMap c(buf->cells.data() + row * hidden, hidden);
      if (t > 0) {
        c = zf * ConstArrayMap(buf->cells.data() + (row - 1) * hidden, hidden) + zi * zg;
      } else {
        c = zi * zg;
      }
      ArrayMap tc(buf->tanh_cells.data() + row * hidden, hidden);
      tc = c.tanh();
      float* h_out = t + 1 < steps ? buf->h_prev.data() + (row + 1) * hidden : h_last->data() + b * hidden;
      ArrayMap(h_out, hidden) = zo * tc;
    }
  }
}

void LstmBackward(const Matrix& x, Index steps, const Matrix& w_ih, const Matrix& w_hh,
                  const Matrix& d_h_last, LstmBuffers* buf, Matrix* d_x, Matrix* d_w_ih,
                  Matrix* d_w_hh, Matrix* d_b_ih, Matrix* d_b_hh) {
  const Index hidden = w_hh.cols();
  const Index g4 = 4 * hidden;
  const Index batch = x.rows() / steps;
  Matrix& dh = buf->d_hidden;
  dh.resize(batch, hidden);
  dh = d_h_last;
  buf->d_cell.setZero(batch, hidden);
  buf->d_gates.resize(x.rows(), g4);

  for (Index t = steps - 1; t >= 0; --t) {
    for (Index b = 0; b < batch; ++b) {
      const Index row = b * steps + t;
      const float* gr = buf->gates.data() + row * g4;
      const ConstArrayMap i(gr, hidden), f(gr + hidden, hidden), g(gr + 2 * hidden, hidden), o(gr + 3 * hidden, hidden);
      const ConstArrayMap tc(buf->tanh_cells.data() + row * hidden, hidden);
      const ConstArrayMap dhb(dh.data() + b * hidden, hidden);
      ArrayMap dc(buf->d_cell.data() + b * hidden, hidden);
      float* dz = buf->d_gates.data() + row * g4;
      ArrayMap dzi(dz, hidden), dzf(dz + hidden, hidden), dzg(dz + 2 * hidden, hidden), dzo(dz + 3 * hidden, hidden);
      dc += dhb * o * (1.0f - tc.square());
      dzo = dhb * tc * o * (1.0f - o);
      dzi = dc * g * i * (1.0f - i);
      dzg = dc * i * (1.0f - g.square());
      if (t > 0) {
        dzf = dc * ConstArrayMap(buf->cells.data() + (row - 1) * hidden, hidden) * f * (1.0f - f);
      } else {
        dzf.setZero();  // c_{-1} = 0
      }
      dc *= f;
    }
    if (t > 0) {
      const ConstStridedMap dz_t(buf->d_gates.data() + t * g4, batch, g4, Eigen::OuterStride<>(steps * g4));
      dh.noalias() = dz_t * w_hh;
    }
  }
  const Matrix& dz = buf->d_gates;
  if (d_w_ih) d_w_ih->noalias() += dz.transpose() * x;
  if (d_x) d_x->noalias() += dz * w_ih;
  // h_prev is zero at t = 0, so one GEMM over all rows gives the sum over steps 1..K-1.
  if (d_w_hh) d_w_hh->noalias() += dz.transpose() * buf->h_prev;
  if (d_b_ih) AddColumnSums(dz, d_b_ih);
  if (d_b_hh) AddColumnSums(dz, d_b_hh);
}

}  // namespace coopnav::nn::detail
