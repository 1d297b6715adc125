// Finite-difference oracle for autodiff tests (header-only, not part of the built library; the
// nn tests use it and so can the tests of modules built on nn). The op runs in float, as in the
// library; the loss sum(y .* R) with a fixed random R is reduced in double outside the tape, and
// central differences are taken in double on that reduction, so the reference is limited only by
// the op's own float rounding.
#pragma once

#include <algorithm>
#include <cmath>
#include <sstream>
#include <functional>
#include <string>
#include <vector>

#include "coopnav/core/rng.hpp"
#include "coopnav/nn/ops.hpp"
#include "coopnav/nn/tape.hpp"

namespace coopnav::nn::test {

inline Matrix RandomMatrix(Rng& rng, Index rows, Index cols, double lo = -1.0, double hi = 1.0) {
  Matrix m(rows, cols);
  for (Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.Uniform(lo, hi));
  return m;
}

using Builder = std::function<Var(Tape&, const std::vector<Var>&)>;

inline double WeightedSum(const Matrix& y, const Matrix& r) {
  double s = 0.0;
  for (Index i = 0; i < y.size(); ++i) s += static_cast<double>(y.data()[i]) * r.data()[i];
  return s;
}

inline double EvalLoss(const Builder& f, const std::vector<Matrix>& inputs, const Matrix& r) {
  Tape tape;
  std::vector<Var> vars;
  for (const Matrix& x : inputs) vars.push_back(tape.Constant(x));
  return WeightedSum(f(tape, vars).value(), r);
}

// Compares d sum(f(inputs) .* R) / d inputs from Backward with central differences of step h.
// Returns "" if every entry agrees within atol + rtol * max(|analytic|, |numeric|), else a
// description of the first mismatches (use as CHECK(CheckGradients(...) == "")).
inline std::string CheckGradients(const std::string& what, const Builder& f, std::vector<Matrix> inputs,
                           std::uint64_t seed = 1, double h = 1e-2, double rtol = 2e-2, double atol = 2e-3) {
  Rng rng(seed);
  Tape tape;
  std::vector<Var> vars;
  for (const Matrix& x : inputs) vars.push_back(tape.Variable(x));
  const Var y = f(tape, vars);
  const Matrix r = RandomMatrix(rng, y.rows(), y.cols());
  const Var loss = Sum(Mul(y, tape.Constant(r)));
  tape.Backward(loss);
  std::ostringstream failures;
  int failed = 0;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    const Matrix analytic = vars[k].grad();
    if (analytic.rows() != inputs[k].rows() || analytic.cols() != inputs[k].cols()) {
      return what + ": gradient of input " + std::to_string(k) + " has the wrong shape";
    }
    for (Index i = 0; i < inputs[k].size(); ++i) {
      std::vector<Matrix> plus = inputs, minus = inputs;
      plus[k].data()[i] += static_cast<float>(h);
      minus[k].data()[i] -= static_cast<float>(h);
      // The float step actually taken, not the nominal h.
      const double step = static_cast<double>(plus[k].data()[i]) - minus[k].data()[i];
      const double numeric = (EvalLoss(f, plus, r) - EvalLoss(f, minus, r)) / step;
      const double a = analytic.data()[i];
      if (!(std::abs(a - numeric) <= atol + rtol * std::max(std::abs(a), std::abs(numeric)))) {
        if (failed++ < 5) {
          failures << what << ": input " << k << " (" << inputs[k].rows() << "x" << inputs[k].cols() << ") element "
                   << i << ": analytic " << a << ", numeric " << numeric << "; ";
        }
      }
    }
  }
  if (failed > 5) failures << "(" << failed << " mismatches in all)";
  return failures.str();
}

}  // namespace coopnav::nn::test
