#include "coopnav/rl/policy.hpp"

#include <catch2/catch.hpp>
#include <cmath>

#include "coopnav/nn/ops.hpp"
#include "coopnav/rl/replay_buffer.hpp"

namespace {
coopnav::SquashedGaussianPolicy MakePolicy(bool moe, int k) {
  coopnav::MasacConfig c;
  c.window = k;
  c.hidden = 8;
  c.num_experts = 3;
  c.moe = moe;
  coopnav::Rng rng(4);
  return coopnav::SquashedGaussianPolicy(coopnav::ActorNetworkConfig(c), rng);
}
coopnav::RlMatrix Windows(int b, int k) {
  coopnav::Rng rng(8);
  coopnav::RlMatrix w(b * k, 33);
  for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] = static_cast<float>(rng.Uniform());
  return w;
}
}  // namespace

TEST_CASE("The tape and no-tape policy paths agree, and the log-prob has the tanh correction", "[rl][policy]") {
  for (bool moe : {true, false}) {
    auto policy = MakePolicy(moe, 3);
    const auto w = Windows(5, 3);
    coopnav::Rng rng(1);
    coopnav::RlMatrix eps;
    coopnav::FillNormal(rng, 5, 3, &eps);
    coopnav::nn::Tape tape;
    const auto s = policy.Sample(tape, w, eps);
    coopnav::PolicyWorkspace ws;
    coopnav::RlMatrix a, lp, det;
    policy.Act(w, eps, &a, &lp, &ws);
    CHECK((a - s.action.value()).cwiseAbs().maxCoeff() < 1e-5f);
    CHECK((lp - s.log_prob.value()).cwiseAbs().maxCoeff() < 1e-4f);
    // log pi(a) = log N(u; mu, sigma) - sum log(1 - a^2), written directly in double.
    for (int b = 0; b < 5; ++b) {
      double expect = 0;
      for (int j = 0; j < 3; ++j) {
        const double mu = ws.actor.mu(b, j), sigma = std::exp(static_cast<double>(ws.actor.log_sigma(b, j)));
        const double u = mu + sigma * eps(b, j);
        expect += -0.5 * std::pow((u - mu) / sigma, 2) - std::log(sigma * std::sqrt(2 * M_PI)) -
                  std::log(1 - std::tanh(u) * std::tanh(u));
      }
      CHECK(lp(b, 0) == Approx(expect).epsilon(1e-4));
    }
    policy.ActDeterministic(w, &det, &ws);
    CHECK((det - ws.actor.mu.array().tanh().matrix()).cwiseAbs().maxCoeff() < 1e-6f);
    CHECK((det - s.deterministic_action.value()).cwiseAbs().maxCoeff() < 1e-5f);
    // Gate weights: a distribution over the experts (ones for the single head).
    CHECK(s.gate.cols() == (moe ? 3 : 1));
    for (int b = 0; b < 5; ++b) CHECK(s.gate.value().row(b).sum() == Approx(1.0f));
    CHECK(policy.num_gates() == (moe ? 3 : 1));
  }
}

TEST_CASE("The policy reads omega from the newest observation of each window", "[rl][policy]") {
  auto policy = MakePolicy(true, 4);
  auto w = Windows(2, 4);
  coopnav::RlMatrix omega;
  policy.ExtractOmega(w, &omega);
  CHECK(omega(1, 0) == w(7, 29));
  CHECK(omega(0, 3) == w(3, 32));
  CHECK_THROWS(policy.ExtractOmega(Windows(2, 3).topRows(5), &omega));
}

TEST_CASE("Cloning windows stacked into the sample's pass give the values and gradients of two passes", "[rl][policy]") {
  using coopnav::nn::Var;
  for (bool moe : {true, false}) {
    auto policy = MakePolicy(moe, 3);
    const auto w = Windows(5, 3);
    coopnav::RlMatrix clone = Windows(4, 3).array() * 0.5f + 0.25f;  // other windows than w
    coopnav::Rng rng(2);
    coopnav::RlMatrix eps, target;
    coopnav::FillNormal(rng, 5, 3, &eps);
    coopnav::FillNormal(rng, 4, 3, &target);
    // The same loss (sampled part + cloning part) through one stacked pass and through two.
    auto loss_of = [&](coopnav::nn::Tape& tape, const coopnav::PolicySample& s, Var det) {
      return Add(Mean(Add(s.log_prob, SumFeatures(s.action))),
                 Sum(Square(Sub(det, tape.Constant(target)))));
    };
    std::vector<coopnav::nn::NamedParameter> params = policy.network().NamedParameters();
    auto gradients = [&]() {
      std::vector<coopnav::RlMatrix> g;
      for (auto& p : params) {
        g.push_back(p.parameter->grad);
        p.parameter->grad.setZero();
      }
      return g;
    };
    for (auto& p : params) p.parameter->grad.setZero();
    coopnav::nn::Tape one;
    const auto s1 = policy.Sample(one, w, eps, &clone);
    REQUIRE(s1.clone_action.rows() == 4);
    REQUIRE(s1.action.rows() == 5);
    REQUIRE(s1.gate.rows() == 5);
    one.Backward(loss_of(one, s1, s1.clone_action));
    const auto g1 = gradients();
    coopnav::nn::Tape two;
    const auto s2 = policy.Sample(two, w, eps);
    const Var det2 = policy.DeterministicAction(two, clone);
    two.Backward(loss_of(two, s2, det2));
    const auto g2 = gradients();
    CHECK((s1.action.value() - s2.action.value()).cwiseAbs().maxCoeff() < 1e-6f);
    CHECK((s1.log_prob.value() - s2.log_prob.value()).cwiseAbs().maxCoeff() < 1e-5f);
    CHECK((s1.gate.value() - s2.gate.value()).cwiseAbs().maxCoeff() < 1e-6f);
    CHECK((s1.clone_action.value() - det2.value()).cwiseAbs().maxCoeff() < 1e-6f);
    float largest = 0.0f;
    for (std::size_t k = 0; k < g1.size(); ++k) {
      REQUIRE(g1[k].rows() == g2[k].rows());
      CHECK((g1[k] - g2[k]).cwiseAbs().maxCoeff() <= 1e-5f * (1.0f + g2[k].cwiseAbs().maxCoeff()));
      largest = std::max(largest, g2[k].cwiseAbs().maxCoeff());
    }
    CHECK(largest > 1e-3f);  // the loss reaches the parameters, so the comparison means something
  }
}
