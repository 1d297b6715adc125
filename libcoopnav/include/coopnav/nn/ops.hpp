// The differentiable ops. Each takes Vars of one tape and records its result on that tape.
// Shapes are (rows x cols) = (batch x features). Wrong shapes throw coopnav::Error naming the op
// and both shapes.
//
// Broadcasting (Add, Sub, Mul, Minimum): each dimension of the two operands is either equal or 1
// in one of them, as in PyTorch; e.g. (B x F) + (1 x F) bias, (B x F) * (B x 1) gate weight,
// (1 x 1) scalar with anything. Gradients are summed over the broadcast dimension.
#pragma once

#include <vector>

#include "coopnav/nn/tape.hpp"

namespace coopnav::nn {

// (n x k) * (k x m).
Var MatMul(Var a, Var b);
// (n x k) * (m x k)^T: a batch times a PyTorch-layout weight [out, in].
Var MatMulTransposed(Var a, Var b);
// x W^T + b for x (n x in), W [out, in] (out x in), b (1 x out): torch.nn.functional.linear.
Var Affine(Var x, Var weight, Var bias);

Var Add(Var a, Var b);
Var Sub(Var a, Var b);
Var Mul(Var a, Var b);
// Elementwise min; the gradient goes to the smaller operand (to `a` on ties), like torch.min.
Var Minimum(Var a, Var b);
// scale * a + shift, elementwise.
Var ScaleShift(Var a, float scale, float shift);

// Along features (columns): the parts have the same number of rows.
Var Concat(const std::vector<Var>& parts);
// Columns [begin, begin + count).
Var Slice(Var a, Index begin, Index count);
// Rows [begin, begin + count): a part of a batch that went through one pass with another.
Var SliceRows(Var a, Index begin, Index count);

// Sum / mean of all elements (1 x 1).
Var Sum(Var a);
Var Mean(Var a);
// Sum over features of each row: (n x f) -> (n x 1).
Var SumFeatures(Var a);

Var Relu(Var a);
Var Tanh(Var a);
Var Sigmoid(Var a);
Var Exp(Var a);
Var Log(Var a);
// log(1 + exp(a)), computed without overflow.
Var Softplus(Var a);
Var Square(Var a);
// Clamped to [lo, hi]; the gradient is zero outside the interval (and passes at its ends, as in
// torch.clamp).
Var Clamp(Var a, float lo, float hi);
// Softmax over the features of each row.
Var Softmax(Var a);

// The reparameterised Gaussian sample mu + exp(log_sigma) * eps with externally supplied
// standard-normal noise `eps` (same shape), so an update is reproducible in a test.
Var GaussianSample(Var mu, Var log_sigma, const Matrix& eps);

// A one-layer LSTM over `steps` time steps, fused into one op with its own backward pass
// (PyTorch's torch.nn.LSTM, batch_first, zero initial state, gate order i, f, g, o).
//   x:         (batch*steps x in), batch-major: row b*steps + t is sample b at time t
//   weight_ih: (4H x in), weight_hh: (4H x H), bias_ih, bias_hh: (1 x 4H)
// Returns the last hidden state (batch x H).
Var LstmLastHidden(Var x, Var weight_ih, Var weight_hh, Var bias_ih, Var bias_hh, Index steps);

inline Var operator+(Var a, Var b) { return Add(a, b); }
inline Var operator-(Var a, Var b) { return Sub(a, b); }
inline Var operator*(Var a, Var b) { return Mul(a, b); }
inline Var operator-(Var a) { return ScaleShift(a, -1.0f, 0.0f); }
inline Var operator+(Var a, float s) { return ScaleShift(a, 1.0f, s); }
inline Var operator+(float s, Var a) { return ScaleShift(a, 1.0f, s); }
inline Var operator-(Var a, float s) { return ScaleShift(a, 1.0f, -s); }
inline Var operator-(float s, Var a) { return ScaleShift(a, -1.0f, s); }
inline Var operator*(Var a, float s) { return ScaleShift(a, s, 0.0f); }
inline Var operator*(float s, Var a) { return ScaleShift(a, s, 0.0f); }

}  // namespace coopnav::nn
