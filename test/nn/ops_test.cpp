#include <catch2/catch.hpp>

#include <cmath>

#include "coopnav/core/error.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/nn/ops.hpp"
#include "nn/gradcheck.hpp"  // libcoopnav/src/nn

using namespace coopnav::nn;
using coopnav::Rng;
using coopnav::nn::test::CheckGradients;
using coopnav::nn::test::RandomMatrix;

namespace {

// Random (rows x cols) shapes, the first trial always batch 1.
struct Shape {
  Index rows, cols;
};
std::vector<Shape> RandomShapes(Rng& rng, int n = 4) {
  std::vector<Shape> shapes;
  for (int i = 0; i < n; ++i) {
    shapes.push_back({i == 0 ? 1 : static_cast<Index>(1 + rng.UniformInt(6)), static_cast<Index>(1 + rng.UniformInt(5))});
  }
  return shapes;
}

// Moves entries away from a kink at `at` so that central differences do not straddle it.
Matrix AwayFrom(Matrix m, float at, float margin = 0.05f) {
  for (Index i = 0; i < m.size(); ++i) {
    float& v = m.data()[i];
    if (std::abs(v - at) < margin) v = at + (v < at ? -margin : margin);
  }
  return m;
}

using Unary = Var (*)(Var);

}  // namespace

TEST_CASE("Elementwise unary ops match finite differences", "[nn][ops]") {
  Rng rng(11);
  const std::vector<std::pair<const char*, Unary>> ops = {
      {"Tanh", Tanh}, {"Sigmoid", Sigmoid}, {"Exp", Exp}, {"Softplus", Softplus},
      {"Square", Square}, {"Softmax", Softmax}, {"Neg", [](Var a) { return -a; }},
      {"ScaleShift", [](Var a) { return ScaleShift(a, -1.5f, 0.25f); }},
      {"SumFeatures", SumFeatures}, {"Sum", Sum}, {"Mean", Mean}};
  for (const auto& [name, op] : ops) {
    for (const Shape s : RandomShapes(rng)) {
      auto f = [op = op](Tape&, const std::vector<Var>& v) { return op(v[0]); };
      CHECK(CheckGradients(name, f, {RandomMatrix(rng, s.rows, s.cols, -2.0, 2.0)}, rng.NextU64()) == "");
    }
  }
  for (const Shape s : RandomShapes(rng)) {
    CHECK(CheckGradients("Relu", [](Tape&, const std::vector<Var>& v) { return Relu(v[0]); },
                   {AwayFrom(RandomMatrix(rng, s.rows, s.cols), 0.0f)}, rng.NextU64()) == "");
    CHECK(CheckGradients("Log", [](Tape&, const std::vector<Var>& v) { return Log(v[0]); },
                   {RandomMatrix(rng, s.rows, s.cols, 0.3, 3.0)}, rng.NextU64()) == "");
    CHECK(CheckGradients("Clamp", [](Tape&, const std::vector<Var>& v) { return Clamp(v[0], -0.5f, 0.4f); },
                   {AwayFrom(AwayFrom(RandomMatrix(rng, s.rows, s.cols), -0.5f), 0.4f)}, rng.NextU64()) == "");
  }
}

TEST_CASE("Clamp has zero gradient outside its interval", "[nn][ops]") {
  Tape tape;
  Matrix x(1, 3);
  x << -7.0f, 0.5f, 3.0f;
  const Var v = tape.Variable(x);
  tape.Backward(Sum(Clamp(v, -5.0f, 2.0f)));
  CHECK(v.grad()(0, 0) == 0.0f);
  CHECK(v.grad()(0, 1) == 1.0f);
  CHECK(v.grad()(0, 2) == 0.0f);
}

TEST_CASE("Softplus and Softmax do not overflow on large inputs", "[nn][ops]") {
  Tape tape;
  Matrix x(1, 3);
  x << -200.0f, 0.0f, 200.0f;
  const Matrix sp = Softplus(tape.Constant(x)).value();
  CHECK(sp(0, 0) == Approx(0.0f).margin(1e-30));
  CHECK(sp(0, 1) == Approx(std::log(2.0f)));
  CHECK(sp(0, 2) == Approx(200.0f));
  const Matrix sm = Softmax(tape.Constant(x)).value();
  CHECK(std::isfinite(sm(0, 0)));
  CHECK(sm(0, 2) == Approx(1.0f));
}

TEST_CASE("Binary ops with broadcasting match finite differences", "[nn][ops]") {
  Rng rng(12);
  using BinaryOp = Var (*)(Var, Var);
  const std::vector<std::pair<const char*, BinaryOp>> ops = {{"Add", Add}, {"Sub", Sub}, {"Mul", Mul}};
  for (const auto& [name, op] : ops) {
    for (const Shape s : RandomShapes(rng)) {
      // Full with full, row vector, column vector and scalar, on either side.
      const std::vector<std::pair<Shape, Shape>> pairs = {
          {s, s}, {s, {1, s.cols}}, {s, {s.rows, 1}}, {s, {1, 1}}, {{1, s.cols}, s}, {{s.rows, 1}, s}, {{1, 1}, s},
          {{s.rows, 1}, {1, s.cols}}};
      for (const auto& [sa, sb] : pairs) {
        auto f = [op = op](Tape&, const std::vector<Var>& v) { return op(v[0], v[1]); };
        CHECK(CheckGradients(name, f, {RandomMatrix(rng, sa.rows, sa.cols), RandomMatrix(rng, sb.rows, sb.cols)},
                       rng.NextU64()) == "");
      }
    }
  }
  for (const Shape s : RandomShapes(rng)) {
    Matrix a = RandomMatrix(rng, s.rows, s.cols);
    Matrix b = RandomMatrix(rng, s.rows, s.cols);
    for (Index i = 0; i < a.size(); ++i) {  // no near-ties for the finite differences
      if (std::abs(a.data()[i] - b.data()[i]) < 0.05f) b.data()[i] = a.data()[i] + 0.1f;
    }
    CHECK(CheckGradients("Minimum", [](Tape&, const std::vector<Var>& v) { return Minimum(v[0], v[1]); }, {a, b},
                   rng.NextU64()) == "");
  }
}

TEST_CASE("Broadcasting rejects incompatible shapes", "[nn][ops]") {
  Tape tape;
  const Var a = tape.Constant(Matrix::Zero(2, 3));
  const Var b = tape.Constant(Matrix::Zero(3, 3));
  REQUIRE_THROWS_WITH(Add(a, b), Catch::Contains("2x3") && Catch::Contains("3x3") && Catch::Contains("broadcast"));
  REQUIRE_THROWS_AS(MatMul(a, a), coopnav::Error);
}

TEST_CASE("Matrix products and Affine match finite differences", "[nn][ops]") {
  Rng rng(13);
  for (const Shape s : RandomShapes(rng)) {
    const Index k = 1 + static_cast<Index>(rng.UniformInt(4));
    CHECK(CheckGradients("MatMul", [](Tape&, const std::vector<Var>& v) { return MatMul(v[0], v[1]); },
                   {RandomMatrix(rng, s.rows, k), RandomMatrix(rng, k, s.cols)}, rng.NextU64()) == "");
    CHECK(CheckGradients("MatMulTransposed", [](Tape&, const std::vector<Var>& v) { return MatMulTransposed(v[0], v[1]); },
                   {RandomMatrix(rng, s.rows, k), RandomMatrix(rng, s.cols, k)}, rng.NextU64()) == "");
    CHECK(CheckGradients("Affine", [](Tape&, const std::vector<Var>& v) { return Affine(v[0], v[1], v[2]); },
                   {RandomMatrix(rng, s.rows, k), RandomMatrix(rng, s.cols, k), RandomMatrix(rng, 1, s.cols)},
                   rng.NextU64()) == "");
  }
}

TEST_CASE("SliceRows matches finite differences and its hand values", "[nn][ops]") {
  Rng rng(19);
  for (const Shape s : RandomShapes(rng)) {
    const Index begin = static_cast<Index>(rng.UniformInt(static_cast<std::uint64_t>(s.rows)));
    const Index count = 1 + static_cast<Index>(rng.UniformInt(static_cast<std::uint64_t>(s.rows - begin)));
    // Square() after the slice, so the gradient of the kept rows depends on their values.
    CHECK(CheckGradients("SliceRows",
                   [=](Tape&, const std::vector<Var>& v) { return Square(SliceRows(v[0], begin, count)); },
                   {RandomMatrix(rng, s.rows, s.cols)}, rng.NextU64()) == "");
  }
  Tape tape;
  Matrix x(3, 2);
  x << 1, 2, 3, 4, 5, 6;
  const Var v = tape.Variable(x);
  const Var tail = SliceRows(v, 1, 2);
  REQUIRE(tail.rows() == 2);
  CHECK(tail.value()(0, 0) == 3.0f);
  CHECK(tail.value()(1, 1) == 6.0f);
  tape.Backward(Sum(Square(tail)));
  CHECK(v.grad()(0, 0) == 0.0f);  // the rows outside the slice get no gradient
  CHECK(v.grad()(2, 1) == 12.0f);
  REQUIRE_THROWS_WITH(SliceRows(tape.Constant(Matrix::Zero(2, 3)), 1, 2), Catch::Contains("outside"));
}

TEST_CASE("Concat and Slice match finite differences", "[nn][ops]") {
  Rng rng(14);
  for (const Shape s : RandomShapes(rng)) {
    CHECK(CheckGradients("Concat",
                   [](Tape&, const std::vector<Var>& v) { return Concat({v[0], v[1], v[2]}); },
                   {RandomMatrix(rng, s.rows, s.cols), RandomMatrix(rng, s.rows, 1), RandomMatrix(rng, s.rows, 2)},
                   rng.NextU64()) == "");
    const Index begin = static_cast<Index>(rng.UniformInt(static_cast<std::uint64_t>(s.cols)));
    const Index count = 1 + static_cast<Index>(rng.UniformInt(static_cast<std::uint64_t>(s.cols - begin)));
    CHECK(CheckGradients("Slice", [=](Tape&, const std::vector<Var>& v) { return Slice(v[0], begin, count); },
                   {RandomMatrix(rng, s.rows, s.cols)}, rng.NextU64()) == "");
  }
  Tape tape;
  REQUIRE_THROWS_WITH(Slice(tape.Constant(Matrix::Zero(2, 3)), 2, 2), Catch::Contains("outside"));
}

TEST_CASE("GaussianSample is mu + exp(log_sigma) * eps with matching gradients", "[nn][ops]") {
  Rng rng(15);
  for (const Shape s : RandomShapes(rng)) {
    const Matrix eps = RandomMatrix(rng, s.rows, s.cols, -2.0, 2.0);
    const Matrix mu = RandomMatrix(rng, s.rows, s.cols);
    const Matrix ls = RandomMatrix(rng, s.rows, s.cols);
    Tape tape;
    const Matrix u = GaussianSample(tape.Constant(mu), tape.Constant(ls), eps).value();
    for (Index i = 0; i < u.size(); ++i) {
      CHECK(u.data()[i] == Approx(mu.data()[i] + std::exp(ls.data()[i]) * eps.data()[i]).epsilon(1e-6));
    }
    CHECK(CheckGradients("GaussianSample",
                   [eps](Tape&, const std::vector<Var>& v) { return GaussianSample(v[0], v[1], eps); }, {mu, ls},
                   rng.NextU64()) == "");
  }
}

// The SAC policy's log-probability with the tanh correction, in the two forms the rl module may
// use: sum(-0.5 eps^2 - log_sigma - 0.5 log(2 pi) - log(1 - tanh(u)^2 + 1e-6)) and the stable
// 2 (log 2 - u - softplus(-2u)) correction.
TEST_CASE("Squashed Gaussian log-probability composes and matches finite differences", "[nn][ops]") {
  Rng rng(16);
  const float half_log_2pi = 0.5f * std::log(2.0f * static_cast<float>(M_PI));
  for (const Shape s : RandomShapes(rng)) {
    const Matrix eps = RandomMatrix(rng, s.rows, 3, -2.0, 2.0);
    auto naive = [eps, half_log_2pi](Tape& t, const std::vector<Var>& v) {
      const Var u = GaussianSample(v[0], v[1], eps);
      const Var a = Tanh(u);
      const Var base = ScaleShift(Square(t.Constant(eps)), -0.5f, -half_log_2pi) - v[1];
      return SumFeatures(base - Log(1.0f + 1e-6f - Square(a)));
    };
    auto stable = [eps, half_log_2pi](Tape& t, const std::vector<Var>& v) {
      const Var u = GaussianSample(v[0], v[1], eps);
      const Var base = ScaleShift(Square(t.Constant(eps)), -0.5f, -half_log_2pi) - v[1];
      const Var correction = 2.0f * (std::log(2.0f) - u - Softplus(-2.0f * u));
      return SumFeatures(base - correction);
    };
    const Matrix mu = RandomMatrix(rng, s.rows, 3, -0.5, 0.5);
    const Matrix ls = RandomMatrix(rng, s.rows, 3, -1.0, 0.0);
    CHECK(CheckGradients("log_prob naive", naive, {mu, ls}, rng.NextU64()) == "");
    CHECK(CheckGradients("log_prob stable", stable, {mu, ls}, rng.NextU64()) == "");
    Tape tape;
    const Matrix a = naive(tape, {tape.Constant(mu), tape.Constant(ls)}).value();
    const Matrix b = stable(tape, {tape.Constant(mu), tape.Constant(ls)}).value();
    for (Index i = 0; i < a.size(); ++i) CHECK(a.data()[i] == Approx(b.data()[i]).margin(1e-3));
  }
}

TEST_CASE("Constants get no gradient and parameters accumulate theirs", "[nn][tape]") {
  Parameter p(1, 2, {2});
  p.value << 1.0f, 2.0f;
  Tape tape;
  const Var c = tape.Constant(Matrix::Ones(3, 2));
  const Var w = tape.Param(&p);
  const Var loss = Sum(Mul(c, w));
  tape.Backward(loss);
  CHECK(p.grad(0, 0) == 3.0f);
  tape.Backward(loss);  // parameters accumulate like PyTorch's .grad
  CHECK(p.grad(0, 1) == 6.0f);
  REQUIRE_THROWS_WITH(tape.Backward(c), Catch::Contains("1x1"));
}

TEST_CASE("A reset tape reuses its nodes and gives the same results", "[nn][tape]") {
  Rng rng(17);
  const Matrix x = RandomMatrix(rng, 4, 3);
  Parameter w(2, 3, {2, 3});
  w.value = RandomMatrix(rng, 2, 3);
  Parameter b(1, 2, {2});
  Tape tape;
  Matrix first_grad;
  float first_loss = 0.0f;
  for (int step = 0; step < 3; ++step) {
    tape.Reset();
    w.grad.setZero();
    const Var loss = Mean(Tanh(Affine(tape.Constant(x), tape.Param(&w), tape.Param(&b))));
    tape.Backward(loss);
    if (step == 0) {
      first_grad = w.grad;
      first_loss = loss.value()(0, 0);
    } else {
      CHECK(loss.value()(0, 0) == first_loss);
      CHECK(w.grad == first_grad);
    }
    CHECK(tape.size() == 6);
  }
}
