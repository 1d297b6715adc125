#include "nn/eigen_config.hpp"  // first: configures Eigen

#include "coopnav/nn/tape.hpp"

#include <algorithm>
#include <atomic>

#include "coopnav/core/error.hpp"
#include "coopnav/nn/ops.hpp"
#include "nn/kernels.hpp"

namespace coopnav::nn {

using detail::Node;
using detail::OpCode;

Parameter::Parameter(Index rows, Index cols, std::vector<std::int64_t> torch_shape)
    : value(Matrix::Zero(rows, cols)), grad(Matrix::Zero(rows, cols)), shape(std::move(torch_shape)) {}

std::uint64_t Parameter::NewParameterVersion() {
  // Only uniqueness matters (no ordering with other memory), hence relaxed.
  static std::atomic<std::uint64_t> counter{0};
  return counter.fetch_add(1, std::memory_order_relaxed) + 1;
}

const Matrix& Var::value() const {
  COOPNAV_THROW_UNLESS(tape_ != nullptr, "nn::Var: used before being assigned");
  return tape_->node(index_).Value();
}

const Matrix& Var::grad() const {
  COOPNAV_THROW_UNLESS(tape_ != nullptr, "nn::Var: used before being assigned");
  return tape_->node(index_).Grad();
}

void Tape::Reset() { size_ = 0; }

Node& Tape::NewNode(OpCode op, Var* out) {
  if (static_cast<std::size_t>(size_) == nodes_.size()) nodes_.push_back(std::make_unique<Node>());
  Node& n = *nodes_[static_cast<std::size_t>(size_)];
  n.op = op;
  n.requires_grad = false;
  n.inputs.clear();
  n.external_value = nullptr;
  n.external_grad = nullptr;
  *out = Var(this, size_);
  ++size_;
  return n;
}

Var Tape::Constant(const Matrix& value) {
  Var v;
  Node& n = NewNode(OpCode::kConstant, &v);
  n.value = value;  // same shape as last step: no reallocation
  return v;
}

Var Tape::Filled(Index rows, Index cols, float value) {
  Var v;
  Node& n = NewNode(OpCode::kConstant, &v);
  n.value.setConstant(rows, cols, value);
  return v;
}

Var Tape::Variable(const Matrix& value) {
  Var v;
  Node& n = NewNode(OpCode::kVariable, &v);
  n.value = value;
  n.requires_grad = true;
  return v;
}

Var Tape::Param(Parameter* parameter) {
  COOPNAV_THROW_UNLESS(parameter != nullptr, "nn::Tape::Param: null parameter");
  if (parameter->grad.rows() != parameter->value.rows() || parameter->grad.cols() != parameter->value.cols()) {
    parameter->grad.setZero(parameter->value.rows(), parameter->value.cols());
  }
  Var v;
  Node& n = NewNode(OpCode::kParameter, &v);
  n.external_value = &parameter->value;
  n.external_grad = &parameter->grad;
  n.requires_grad = true;
  return v;
}

Var Tape::Frozen(const Parameter* parameter) {
  COOPNAV_THROW_UNLESS(parameter != nullptr, "nn::Tape::Frozen: null parameter");
  Var v;
  Node& n = NewNode(OpCode::kConstant, &v);
  n.external_value = &parameter->value;
  return v;
}

void Tape::Backward(Var loss) {
  COOPNAV_THROW_UNLESS(loss.valid() && &loss.tape() == this && loss.index() < size_,
                       "nn::Tape::Backward: the loss is not a node of this tape");
  const Matrix& lv = loss.value();
  COOPNAV_THROW_UNLESS(lv.rows() == 1 && lv.cols() == 1,
                       "nn::Tape::Backward: the loss must be 1x1, got " << lv.rows() << "x" << lv.cols());
  for (int i = 0; i <= loss.index(); ++i) {
    Node& n = node(i);
    if (n.requires_grad && n.op != OpCode::kParameter) n.grad.setZero(n.Value().rows(), n.Value().cols());
  }
  node(loss.index()).Grad()(0, 0) += 1.0f;
  for (int i = loss.index(); i >= 0; --i) {
    const Node& n = node(i);
    if (!n.requires_grad || n.op == OpCode::kConstant || n.op == OpCode::kVariable || n.op == OpCode::kParameter) {
      continue;
    }
    BackwardNode(i);
  }
}

// ---- op recording ------------------------------------------------------------------------------

namespace detail {

struct OpRecorder {
  static Node& Of(Var v) { return v.tape().node(v.index()); }

  static void Check(Var v, const char* op) {
    COOPNAV_THROW_UNLESS(v.valid(), "nn::" << op << ": input Var is not assigned");
    COOPNAV_THROW_UNLESS(v.index() < v.tape().size(), "nn::" << op << ": input Var is stale (tape was reset)");
  }

  static Tape& Common(Var a, Var b, const char* op) {
    Check(a, op);
    Check(b, op);
    COOPNAV_THROW_UNLESS(&a.tape() == &b.tape(), "nn::" << op << ": inputs belong to different tapes");
    return a.tape();
  }

  // Records a node with the given inputs; requires_grad if any input requires it.
  static Node& New(Tape& tape, OpCode op, std::initializer_list<Var> inputs, Var* out) {
    bool rg = false;
    for (Var v : inputs) rg = rg || Of(v).requires_grad;
    Node& n = tape.NewNode(op, out);
    for (Var v : inputs) n.inputs.push_back(v.index());
    n.requires_grad = rg;
    return n;
  }

  static void Backward(Tape& tape, int i);
};

}  // namespace detail

using detail::OpRecorder;

namespace {

std::string ShapeOf(const Matrix& m) { return std::to_string(m.rows()) + "x" + std::to_string(m.cols()); }

Index BroadcastDim(Index a, Index b, bool* ok) {
  if (a == b) return a;
  if (a == 1) return b;
  if (b == 1) return a;
  *ok = false;
  return a;
}

// `m` broadcast to (rows x cols): m itself when it has that shape, else a copy in `scratch`.
const Matrix& Expand(const Matrix& m, Index rows, Index cols, Matrix* scratch) {
  if (m.rows() == rows && m.cols() == cols) return m;
  scratch->resize(rows, cols);
  *scratch = m.replicate(rows / m.rows(), cols / m.cols());
  return *scratch;
}

// g += full, summed over the dimensions along which g was broadcast.
void AccumulateReduced(const Matrix& full, Matrix* g) {
  if (g->rows() == full.rows() && g->cols() == full.cols()) {
    *g += full;
  } else if (g->rows() == 1 && g->cols() == 1) {
    (*g)(0, 0) += full.sum();
  } else if (g->rows() == 1) {
    detail::AddColumnSums(full, g);
  } else {
    g->col(0) += full.rowwise().sum();
  }
}

Var Binary(OpCode op, Var a, Var b, const char* name) {
  Tape& tape = OpRecorder::Common(a, b, name);
  const Matrix& av = a.value();
  const Matrix& bv = b.value();
  bool ok = true;
  const Index rows = BroadcastDim(av.rows(), bv.rows(), &ok);
  const Index cols = BroadcastDim(av.cols(), bv.cols(), &ok);
  COOPNAV_THROW_UNLESS(ok, "nn::" << name << ": shapes " << ShapeOf(av) << " and " << ShapeOf(bv)
                                  << " do not broadcast");
  Var out;
  Node& n = OpRecorder::New(tape, op, {a, b}, &out);
  const Matrix& A = Expand(av, rows, cols, &n.aux[0]);
  const Matrix& B = Expand(bv, rows, cols, &n.aux[1]);
  n.value.resize(rows, cols);
  switch (op) {
    case OpCode::kAdd: n.value = A + B; break;
    case OpCode::kSub: n.value = A - B; break;
    case OpCode::kMul: n.value.array() = A.array() * B.array(); break;
    case OpCode::kMinimum: n.value.array() = A.array().min(B.array()); break;
    default: COOPNAV_DEMAND(false);
  }
  return out;
}

Var Unary(OpCode op, Var a, const char* name, float f0 = 0.0f, float f1 = 0.0f) {
  OpRecorder::Check(a, name);
  const Matrix& x = a.value();
  Var out;
  Node& n = OpRecorder::New(a.tape(), op, {a}, &out);
  n.f0 = f0;
  n.f1 = f1;
  n.value.resize(x.rows(), x.cols());
  auto xa = x.array();
  auto y = n.value.array();
  switch (op) {
    case OpCode::kScaleShift: y = f0 * xa + f1; break;
    case OpCode::kRelu: y = xa.max(0.0f); break;
    case OpCode::kTanh: y = xa.tanh(); break;
    case OpCode::kSigmoid: y = (1.0f + (-xa).exp()).inverse(); break;
    case OpCode::kExp: y = xa.exp(); break;
    case OpCode::kLog: y = xa.log(); break;
    case OpCode::kSoftplus: y = xa.max(0.0f) + (-xa.abs()).exp().log1p(); break;
    case OpCode::kSquare: y = xa.square(); break;
    case OpCode::kClamp: y = xa.max(f0).min(f1); break;
    case OpCode::kSoftmax: detail::SoftmaxRows(x, &n.value); break;
    default: COOPNAV_DEMAND(false);
  }
  return out;
}

}  // namespace

Var MatMul(Var a, Var b) {
  Tape& tape = OpRecorder::Common(a, b, "MatMul");
  const Matrix& av = a.value();
  const Matrix& bv = b.value();
  COOPNAV_THROW_UNLESS(av.cols() == bv.rows(),
                       "nn::MatMul: shapes " << ShapeOf(av) << " and " << ShapeOf(bv) << " do not chain");
  Var out;
  Node& n = OpRecorder::New(tape, OpCode::kMatMul, {a, b}, &out);
  n.value.resize(av.rows(), bv.cols());
  detail::Gemm(detail::GemmOp::kNN, av, bv, &n.value, false);
  return out;
}

Var MatMulTransposed(Var a, Var b) {
  Tape& tape = OpRecorder::Common(a, b, "MatMulTransposed");
  const Matrix& av = a.value();
  const Matrix& bv = b.value();
  COOPNAV_THROW_UNLESS(av.cols() == bv.cols(), "nn::MatMulTransposed: shapes " << ShapeOf(av) << " and "
                                                   << ShapeOf(bv) << " need the same number of columns");
  Var out;
  Node& n = OpRecorder::New(tape, OpCode::kMatMulBT, {a, b}, &out);
  n.value.resize(av.rows(), bv.rows());
  detail::Gemm(detail::GemmOp::kNT, av, bv, &n.value, false);
  return out;
}

Var Affine(Var x, Var weight, Var bias) {
  Tape& tape = OpRecorder::Common(x, weight, "Affine");
  OpRecorder::Common(x, bias, "Affine");
  const Matrix& xv = x.value();
  const Matrix& wv = weight.value();
  const Matrix& bv = bias.value();
  COOPNAV_THROW_UNLESS(xv.cols() == wv.cols() && bv.rows() == 1 && bv.cols() == wv.rows(),
                       "nn::Affine: input " << ShapeOf(xv) << ", weight " << ShapeOf(wv) << ", bias " << ShapeOf(bv)
                                            << " do not fit (weight is out x in, bias 1 x out)");
  Var out;
  Node& n = OpRecorder::New(tape, OpCode::kAffine, {x, weight, bias}, &out);
  detail::AffineForward(xv, wv, bv, &n.value);
  return out;
}

Var Add(Var a, Var b) { return Binary(OpCode::kAdd, a, b, "Add"); }
Var Sub(Var a, Var b) { return Binary(OpCode::kSub, a, b, "Sub"); }
Var Mul(Var a, Var b) { return Binary(OpCode::kMul, a, b, "Mul"); }
Var Minimum(Var a, Var b) { return Binary(OpCode::kMinimum, a, b, "Minimum"); }
Var ScaleShift(Var a, float scale, float shift) { return Unary(OpCode::kScaleShift, a, "ScaleShift", scale, shift); }
Var Relu(Var a) { return Unary(OpCode::kRelu, a, "Relu"); }
Var Tanh(Var a) { return Unary(OpCode::kTanh, a, "Tanh"); }
Var Sigmoid(Var a) { return Unary(OpCode::kSigmoid, a, "Sigmoid"); }
Var Exp(Var a) { return Unary(OpCode::kExp, a, "Exp"); }
Var Log(Var a) { return Unary(OpCode::kLog, a, "Log"); }
Var Softplus(Var a) { return Unary(OpCode::kSoftplus, a, "Softplus"); }
Var Square(Var a) { return Unary(OpCode::kSquare, a, "Square"); }
Var Softmax(Var a) { return Unary(OpCode::kSoftmax, a, "Softmax"); }

Var Clamp(Var a, float lo, float hi) {
  COOPNAV_THROW_UNLESS(lo <= hi, "nn::Clamp: lo " << lo << " is greater than hi " << hi);
  return Unary(OpCode::kClamp, a, "Clamp", lo, hi);
}

Var Concat(const std::vector<Var>& parts) {
  COOPNAV_THROW_UNLESS(!parts.empty(), "nn::Concat: no inputs");
  OpRecorder::Check(parts[0], "Concat");
  Tape& tape = parts[0].tape();
  const Index rows = parts[0].rows();
  Index cols = 0;
  bool rg = false;
  for (Var p : parts) {
    OpRecorder::Common(parts[0], p, "Concat");
    COOPNAV_THROW_UNLESS(p.rows() == rows, "nn::Concat: parts have " << rows << " and " << p.rows() << " rows");
    cols += p.cols();
    rg = rg || OpRecorder::Of(p).requires_grad;
  }
  Var out;
  Node& n = OpRecorder::New(tape, OpCode::kConcat, {}, &out);
  n.requires_grad = rg;
  n.value.resize(rows, cols);
  Index c = 0;
  for (Var p : parts) {
    n.inputs.push_back(p.index());
    n.value.middleCols(c, p.cols()) = p.value();
    c += p.cols();
  }
  return out;
}

Var Slice(Var a, Index begin, Index count) {
  OpRecorder::Check(a, "Slice");
  const Matrix& x = a.value();
  COOPNAV_THROW_UNLESS(begin >= 0 && count > 0 && begin + count <= x.cols(),
                       "nn::Slice: columns [" << begin << ", " << begin + count << ") outside 0.." << x.cols());
  Var out;
  Node& n = OpRecorder::New(a.tape(), OpCode::kSlice, {a}, &out);
  n.i0 = begin;
  n.i1 = count;
  n.value.resize(x.rows(), count);
  n.value = x.middleCols(begin, count);
  return out;
}

Var SliceRows(Var a, Index begin, Index count) {
  OpRecorder::Check(a, "SliceRows");
  const Matrix& x = a.value();
  COOPNAV_THROW_UNLESS(begin >= 0 && count > 0 && begin + count <= x.rows(),
                       "nn::SliceRows: rows [" << begin << ", " << begin + count << ") outside 0.." << x.rows());
  Var out;
  Node& n = OpRecorder::New(a.tape(), OpCode::kSliceRows, {a}, &out);
  n.i0 = begin;
  n.i1 = count;
  n.value.resize(count, x.cols());
  n.value = x.middleRows(begin, count);
  return out;
}

Var Sum(Var a) {
  OpRecorder::Check(a, "Sum");
  Var out;
  Node& n = OpRecorder::New(a.tape(), OpCode::kSum, {a}, &out);
  n.value.resize(1, 1);
  n.value(0, 0) = a.value().sum();
  return out;
}

Var Mean(Var a) {
  OpRecorder::Check(a, "Mean");
  Var out;
  Node& n = OpRecorder::New(a.tape(), OpCode::kMean, {a}, &out);
  n.value.resize(1, 1);
  n.value(0, 0) = a.value().mean();
  return out;
}

Var SumFeatures(Var a) {
  OpRecorder::Check(a, "SumFeatures");
  const Matrix& x = a.value();
  Var out;
  Node& n = OpRecorder::New(a.tape(), OpCode::kSumFeatures, {a}, &out);
  n.value.resize(x.rows(), 1);
  n.value.col(0) = x.rowwise().sum();
  return out;
}

Var GaussianSample(Var mu, Var log_sigma, const Matrix& eps) {
  Tape& tape = OpRecorder::Common(mu, log_sigma, "GaussianSample");
  const Matrix& m = mu.value();
  const Matrix& s = log_sigma.value();
  COOPNAV_THROW_UNLESS(m.rows() == s.rows() && m.cols() == s.cols() && eps.rows() == m.rows() && eps.cols() == m.cols(),
                       "nn::GaussianSample: mu " << ShapeOf(m) << ", log_sigma " << ShapeOf(s) << ", eps "
                                                 << ShapeOf(eps) << " must have one shape");
  Var out;
  Node& n = OpRecorder::New(tape, OpCode::kGaussianSample, {mu, log_sigma}, &out);
  n.aux[0].resize(m.rows(), m.cols());
  n.aux[0].array() = s.array().exp() * eps.array();  // sigma * eps, also d u / d log_sigma
  n.value.resize(m.rows(), m.cols());
  n.value = m + n.aux[0];
  return out;
}

Var LstmLastHidden(Var x, Var weight_ih, Var weight_hh, Var bias_ih, Var bias_hh, Index steps) {
  Tape& tape = OpRecorder::Common(x, weight_ih, "LstmLastHidden");
  OpRecorder::Common(x, weight_hh, "LstmLastHidden");
  OpRecorder::Common(x, bias_ih, "LstmLastHidden");
  OpRecorder::Common(x, bias_hh, "LstmLastHidden");
  const Matrix& xv = x.value();
  const Matrix& wih = weight_ih.value();
  const Matrix& whh = weight_hh.value();
  const Index h = whh.cols();
  COOPNAV_THROW_UNLESS(steps > 0 && xv.rows() % steps == 0 && xv.rows() > 0,
                       "nn::LstmLastHidden: " << xv.rows() << " input rows are not a whole number of " << steps
                                              << "-step sequences");
  COOPNAV_THROW_UNLESS(whh.rows() == 4 * h && wih.rows() == 4 * h && wih.cols() == xv.cols() &&
                           bias_ih.rows() == 1 && bias_ih.cols() == 4 * h && bias_hh.rows() == 1 &&
                           bias_hh.cols() == 4 * h,
                       "nn::LstmLastHidden: input " << ShapeOf(xv) << ", weight_ih " << ShapeOf(wih) << ", weight_hh "
                                                    << ShapeOf(whh) << ", biases " << ShapeOf(bias_ih.value())
                                                    << " and " << ShapeOf(bias_hh.value()) << " do not fit");
  Var out;
  Node& n = OpRecorder::New(tape, OpCode::kLstm, {x, weight_ih, weight_hh, bias_ih, bias_hh}, &out);
  n.i0 = steps;
  static_assert(sizeof(n.aux) / sizeof(n.aux[0]) >= detail::kLstmBufferCount, "Node::aux too small for the LSTM");
  detail::LstmBuffers buffers = detail::LstmBuffersOf(n.aux);
  detail::LstmForward(xv, steps, wih, whh, bias_ih.value(), bias_hh.value(), &buffers, &n.value);
  return out;
}

// ---- backward ----------------------------------------------------------------------------------

void Tape::BackwardNode(int i) { OpRecorder::Backward(*this, i); }

void detail::OpRecorder::Backward(Tape& tape, int index) {
  Node& n = tape.node(index);
  const Matrix& dy = n.grad;
  auto input = [&](int k) -> Node& { return tape.node(n.inputs[static_cast<std::size_t>(k)]); };
  auto needs = [&](int k) { return input(k).requires_grad; };
  switch (n.op) {
    case OpCode::kMatMul: {
      Node& a = input(0);
      Node& b = input(1);
      if (a.requires_grad) detail::Gemm(detail::GemmOp::kNT, dy, b.Value(), &a.Grad(), true);
      if (b.requires_grad) detail::Gemm(detail::GemmOp::kTN, a.Value(), dy, &b.Grad(), true);
      break;
    }
    case OpCode::kMatMulBT: {
      Node& a = input(0);
      Node& b = input(1);
      if (a.requires_grad) detail::Gemm(detail::GemmOp::kNN, dy, b.Value(), &a.Grad(), true);
      if (b.requires_grad) detail::Gemm(detail::GemmOp::kTN, dy, a.Value(), &b.Grad(), true);
      break;
    }
    case OpCode::kAffine: {
      Node& x = input(0);
      Node& w = input(1);
      Node& b = input(2);
      if (x.requires_grad) detail::Gemm(detail::GemmOp::kNN, dy, w.Value(), &x.Grad(), true);
      if (w.requires_grad) detail::Gemm(detail::GemmOp::kTN, dy, x.Value(), &w.Grad(), true);
      if (b.requires_grad) detail::AddColumnSums(dy, &b.Grad());
      break;
    }
    case OpCode::kAdd:
    case OpCode::kSub:
    case OpCode::kMul:
    case OpCode::kMinimum: {
      const Index rows = n.value.rows(), cols = n.value.cols();
      const Matrix& A = Expand(input(0).Value(), rows, cols, &n.aux[0]);
      const Matrix& B = Expand(input(1).Value(), rows, cols, &n.aux[1]);
      Matrix& full = n.aux[2];
      for (int k = 0; k < 2; ++k) {
        if (!needs(k)) continue;
        Matrix& g = input(k).Grad();
        const bool direct = g.rows() == rows && g.cols() == cols;
        if (n.op == OpCode::kAdd || (n.op == OpCode::kSub && k == 0)) {
          AccumulateReduced(dy, &g);
          continue;
        }
        if (n.op == OpCode::kSub) {
          if (direct) g -= dy; else { full = -dy; AccumulateReduced(full, &g); }
          continue;
        }
        full.resize(rows, cols);
        if (n.op == OpCode::kMul) {
          full.array() = dy.array() * (k == 0 ? B : A).array();
        } else if (k == 0) {
          full.array() = (A.array() <= B.array()).select(dy.array(), 0.0f);
        } else {
          full.array() = (A.array() <= B.array()).select(0.0f, dy.array());
        }
        AccumulateReduced(full, &g);
      }
      break;
    }
    case OpCode::kScaleShift:
      input(0).Grad() += n.f0 * dy;
      break;
    case OpCode::kConcat: {
      Index c = 0;
      for (std::size_t k = 0; k < n.inputs.size(); ++k) {
        Node& p = tape.node(n.inputs[k]);
        const Index w = p.Value().cols();
        if (p.requires_grad) p.Grad() += dy.middleCols(c, w);
        c += w;
      }
      break;
    }
    case OpCode::kSlice:
      input(0).Grad().middleCols(n.i0, n.i1) += dy;
      break;
    case OpCode::kSliceRows:
      input(0).Grad().middleRows(n.i0, n.i1) += dy;
      break;
    case OpCode::kSum:
      input(0).Grad().array() += dy(0, 0);
      break;
    case OpCode::kMean: {
      Matrix& g = input(0).Grad();
      g.array() += dy(0, 0) / static_cast<float>(g.size());
      break;
    }
    case OpCode::kSumFeatures:
      input(0).Grad().array().colwise() += dy.col(0).array();
      break;
    case OpCode::kRelu:
      input(0).Grad().array() += (input(0).Value().array() > 0.0f).select(dy.array(), 0.0f);
      break;
    case OpCode::kTanh:
      input(0).Grad().array() += dy.array() * (1.0f - n.value.array().square());
      break;
    case OpCode::kSigmoid:
      input(0).Grad().array() += dy.array() * n.value.array() * (1.0f - n.value.array());
      break;
    case OpCode::kExp:
      input(0).Grad().array() += dy.array() * n.value.array();
      break;
    case OpCode::kLog:
      input(0).Grad().array() += dy.array() / input(0).Value().array();
      break;
    case OpCode::kSoftplus: {
      const auto x = input(0).Value().array();
      input(0).Grad().array() += dy.array() * (1.0f + (-x).exp()).inverse();
      break;
    }
    case OpCode::kSquare:
      input(0).Grad().array() += 2.0f * dy.array() * input(0).Value().array();
      break;
    case OpCode::kClamp: {
      const auto x = input(0).Value().array();
      input(0).Grad().array() += (x >= n.f0 && x <= n.f1).select(dy.array(), 0.0f);
      break;
    }
    case OpCode::kSoftmax: {
      Matrix& g = input(0).Grad();
      for (Index r = 0; r < dy.rows(); ++r) {
        const float s = dy.row(r).dot(n.value.row(r));
        g.row(r).array() += n.value.row(r).array() * (dy.row(r).array() - s);
      }
      break;
    }
    case OpCode::kGaussianSample:
      if (needs(0)) input(0).Grad() += dy;
      if (needs(1)) input(1).Grad().array() += dy.array() * n.aux[0].array();
      break;
    case OpCode::kLstm: {
      auto grad_if = [&](int k) { return needs(k) ? &input(k).Grad() : nullptr; };
      detail::LstmBuffers buffers = detail::LstmBuffersOf(n.aux);
      detail::LstmBackward(input(0).Value(), n.i0, input(1).Value(), input(2).Value(), dy, &buffers, grad_if(0),
                           grad_if(1), grad_if(2), grad_if(3), grad_if(4));
      break;
    }
    case OpCode::kConstant:
    case OpCode::kVariable:
    case OpCode::kParameter:
      break;
  }
}

}  // namespace coopnav::nn
