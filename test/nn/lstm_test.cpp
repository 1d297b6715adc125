#include <catch2/catch.hpp>

#include "coopnav/core/rng.hpp"
#include "coopnav/nn/ops.hpp"
#include "nn/gradcheck.hpp"  // libcoopnav/src/nn

using namespace coopnav::nn;
using coopnav::Rng;
using coopnav::nn::test::CheckGradients;
using coopnav::nn::test::RandomMatrix;

namespace {

// The same LSTM composed from primitive ops, one step at a time: the oracle for the fused op.
// xs[t] is the (B x in) input of step t.
Var ComposedLstm(const std::vector<Var>& xs, Var w_ih, Var w_hh, Var b_ih, Var b_hh, Index hidden) {
  Tape& tape = xs[0].tape();
  const Index batch = xs[0].rows();
  Var h = tape.Constant(Matrix::Zero(batch, hidden));
  Var c = tape.Constant(Matrix::Zero(batch, hidden));
  for (const Var x : xs) {
    const Var z = Affine(x, w_ih, b_ih) + MatMulTransposed(h, w_hh) + b_hh;
    const Var i = Sigmoid(Slice(z, 0, hidden));
    const Var f = Sigmoid(Slice(z, hidden, hidden));
    const Var g = Tanh(Slice(z, 2 * hidden, hidden));
    const Var o = Sigmoid(Slice(z, 3 * hidden, hidden));
    c = f * c + i * g;
    h = o * Tanh(c);
  }
  return h;
}

// Rows b*steps + t of `x` for one t.
Matrix StepRows(const Matrix& x, Index steps, Index t) {
  Matrix out(x.rows() / steps, x.cols());
  for (Index b = 0; b < out.rows(); ++b) out.row(b) = x.row(b * steps + t);
  return out;
}

}  // namespace

TEST_CASE("Fused LSTM gradients match finite differences", "[nn][lstm]") {
  Rng rng(21);
  struct Case {
    Index batch, steps, in, hidden;
  };
  for (const Case c : {Case{1, 1, 2, 2}, Case{1, 4, 3, 2}, Case{3, 3, 2, 3}, Case{2, 5, 4, 2}}) {
    const Index h4 = 4 * c.hidden;
    auto f = [c](Tape&, const std::vector<Var>& v) { return LstmLastHidden(v[0], v[1], v[2], v[3], v[4], c.steps); };
    CHECK(CheckGradients("LstmLastHidden", f,
                   {RandomMatrix(rng, c.batch * c.steps, c.in), RandomMatrix(rng, h4, c.in),
                    RandomMatrix(rng, h4, c.hidden), RandomMatrix(rng, 1, h4), RandomMatrix(rng, 1, h4)},
                   rng.NextU64()) == "");
  }
}

TEST_CASE("Fused LSTM equals the LSTM composed from primitive ops, values and gradients", "[nn][lstm]") {
  Rng rng(22);
  struct Case {
    Index batch, steps, in, hidden;
  };
  for (const Case c : {Case{1, 1, 3, 4}, Case{1, 16, 5, 8}, Case{7, 6, 9, 16}, Case{4, 16, 33, 32}}) {
    const Index h4 = 4 * c.hidden;
    const Matrix x = RandomMatrix(rng, c.batch * c.steps, c.in);
    const Matrix r = RandomMatrix(rng, c.batch, c.hidden);
    Parameter w_ih(h4, c.in, {h4, c.in}), w_hh(h4, c.hidden, {h4, c.hidden}), b_ih(1, h4, {h4}), b_hh(1, h4, {h4});
    for (Parameter* p : {&w_ih, &w_hh, &b_ih, &b_hh}) p->value = RandomMatrix(rng, p->value.rows(), p->value.cols(), -0.5, 0.5);

    Tape fused_tape;
    const Var xf = fused_tape.Variable(x);
    const Var hf = LstmLastHidden(xf, fused_tape.Param(&w_ih), fused_tape.Param(&w_hh), fused_tape.Param(&b_ih),
                                  fused_tape.Param(&b_hh), c.steps);
    fused_tape.Backward(Sum(Mul(hf, fused_tape.Constant(r))));
    std::vector<Matrix> fused_grads;
    for (Parameter* p : {&w_ih, &w_hh, &b_ih, &b_hh}) {
      fused_grads.push_back(p->grad);
      p->grad.setZero();
    }

    Tape tape;
    std::vector<Var> xs;
    for (Index t = 0; t < c.steps; ++t) xs.push_back(tape.Variable(StepRows(x, c.steps, t)));
    const Var hc = ComposedLstm(xs, tape.Param(&w_ih), tape.Param(&w_hh), tape.Param(&b_ih), tape.Param(&b_hh), c.hidden);
    tape.Backward(Sum(Mul(hc, tape.Constant(r))));

    INFO("batch " << c.batch << " steps " << c.steps << " in " << c.in << " hidden " << c.hidden);
    CHECK(hf.value().isApprox(hc.value(), 1e-5f));
    int k = 0;
    for (Parameter* p : {&w_ih, &w_hh, &b_ih, &b_hh}) {
      INFO("parameter " << k);
      CHECK(fused_grads[static_cast<std::size_t>(k)].isApprox(p->grad, 1e-4f));
      ++k;
    }
    for (Index t = 0; t < c.steps; ++t) {
      INFO("input step " << t);
      CHECK(StepRows(xf.grad(), c.steps, t).isApprox(xs[static_cast<std::size_t>(t)].grad(), 1e-4f));
    }
  }
}

TEST_CASE("LstmLastHidden rejects inputs that are not whole sequences", "[nn][lstm]") {
  Tape tape;
  const Var x = tape.Constant(Matrix::Zero(5, 2));
  const Var w_ih = tape.Constant(Matrix::Zero(8, 2));
  const Var w_hh = tape.Constant(Matrix::Zero(8, 2));
  const Var b = tape.Constant(Matrix::Zero(1, 8));
  REQUIRE_THROWS_WITH(LstmLastHidden(x, w_ih, w_hh, b, b, 2), Catch::Contains("whole number"));
  REQUIRE_THROWS_WITH(LstmLastHidden(tape.Constant(Matrix::Zero(4, 3)), w_ih, w_hh, b, b, 2),
                      Catch::Contains("do not fit"));
}
