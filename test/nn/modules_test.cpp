#include <catch2/catch.hpp>

#include <cmath>

#include "coopnav/core/error.hpp"
#include "coopnav/nn/moe_actor.hpp"
#include "coopnav/nn/ops.hpp"
#include "coopnav/nn/safetensors.hpp"
#include "nn/gradcheck.hpp"  // libcoopnav/src/nn

using namespace coopnav::nn;
using coopnav::Rng;
using coopnav::nn::test::RandomMatrix;

namespace {

std::vector<std::string> Names(Module& m) {
  std::vector<std::string> out;
  for (const auto& p : m.NamedParameters()) out.push_back(p.name);
  return out;
}

MoeActorConfig TinyConfig(bool use_moe) {
  MoeActorConfig c;
  c.obs_dim = 5;
  c.window = 3;
  c.hidden = 4;
  c.omega_dim = 2;
  c.num_experts = 3;
  c.action_dim = 2;
  c.use_moe = use_moe;
  return c;
}

// d/d theta of sum(mu .* R1) + sum(log_sigma .* R2) + sum(gate .* R3), analytic vs central
// differences over every parameter entry.
void CheckActorGradients(MoeActor& actor, const Matrix& window, const Matrix& omega, Rng& rng) {
  Tape tape;
  ActorOutput out = actor.Forward(tape, tape.Constant(window), tape.Constant(omega));
  const Matrix r1 = RandomMatrix(rng, out.mu.rows(), out.mu.cols());
  const Matrix r2 = RandomMatrix(rng, out.log_sigma.rows(), out.log_sigma.cols());
  const Matrix r3 = RandomMatrix(rng, out.gate.rows(), out.gate.cols());
  auto loss_of = [&](const ActorOutput& o) {
    return coopnav::nn::test::WeightedSum(o.mu.value(), r1) + coopnav::nn::test::WeightedSum(o.log_sigma.value(), r2) +
           coopnav::nn::test::WeightedSum(o.gate.value(), r3);
  };
  const Var loss = Sum(Mul(out.mu, tape.Constant(r1))) + Sum(Mul(out.log_sigma, tape.Constant(r2))) +
                   Sum(Mul(out.gate, tape.Constant(r3)));
  actor.ZeroGrad();
  tape.Backward(loss);
  const double h = 1e-2;
  const double center = loss_of(out);
  auto tolerance = [](double x, double y) { return 2e-3 + 2e-2 * std::max(std::abs(x), std::abs(y)); };
  int checked = 0, at_kink = 0;
  for (const auto& np : actor.NamedParameters()) {
    Parameter& p = *np.parameter;
    const Matrix analytic = p.grad;
    for (Index i = 0; i < p.value.size(); ++i) {
      const float saved = p.value.data()[i];
      Tape t;
      p.value.data()[i] = saved + static_cast<float>(h);
      const double up = loss_of(actor.Forward(t, t.Constant(window), t.Constant(omega)));
      const double step_up = static_cast<double>(p.value.data()[i]) - saved;
      t.Reset();
      p.value.data()[i] = saved - static_cast<float>(h);
      const double down = loss_of(actor.Forward(t, t.Constant(window), t.Constant(omega)));
      const double step_down = saved - static_cast<double>(p.value.data()[i]);
      p.value.data()[i] = saved;
      const double numeric = (up - down) / (step_up + step_down);
      const double a = analytic.data()[i];
      // A ReLU (or the clamp) switching inside [saved - h, saved + h] kinks the loss there: the
      // one-sided slopes disagree, the central difference averages two different derivatives,
      // and the analytic gradient (a one-sided derivative) matches one of the slopes instead.
      // Such entries are counted; they must be rare, and every other entry must match.
      const double slope_up = (up - center) / step_up, slope_down = (center - down) / step_down;
      const bool central_ok = std::abs(a - numeric) <= tolerance(a, numeric);
      const bool kinked = std::abs(slope_up - slope_down) > tolerance(slope_up, slope_down);
      const bool one_sided_ok =
          std::abs(a - slope_up) <= tolerance(a, slope_up) || std::abs(a - slope_down) <= tolerance(a, slope_down);
      if (!central_ok && kinked && one_sided_ok) {
        ++at_kink;
        continue;
      }
      ++checked;
      INFO(np.name << "[" << i << "]: analytic " << a << ", numeric " << numeric << " (one-sided " << slope_up
                   << ", " << slope_down << ")");
      CHECK(central_ok);
    }
  }
  INFO(checked << " entries compared, " << at_kink << " at a kink");
  CHECK(at_kink * 20 <= checked);  // kinks are rare: at most 5% of the entries
}

}  // namespace

TEST_CASE("Linear, Mlp and Lstm register PyTorch state_dict names in a fixed order", "[nn][modules]") {
  Rng rng(1);
  Linear linear(3, 2, rng);
  CHECK(Names(linear) == std::vector<std::string>{"weight", "bias"});
  CHECK(linear.weight().shape == std::vector<std::int64_t>{2, 3});
  CHECK(linear.bias().shape == std::vector<std::int64_t>{2});
  Mlp mlp({4, 8, 8, 1}, rng);
  CHECK(Names(mlp) == std::vector<std::string>{"0.weight", "0.bias", "2.weight", "2.bias", "4.weight", "4.bias"});
  Lstm lstm(5, 6, rng);
  CHECK(Names(lstm) == std::vector<std::string>{"weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0"});
  CHECK(lstm.weight_ih().shape == std::vector<std::int64_t>{24, 5});
  CHECK(lstm.weight_hh().shape == std::vector<std::int64_t>{24, 6});
  CHECK(lstm.bias_hh().shape == std::vector<std::int64_t>{24});
}

TEST_CASE("Initialisation follows PyTorch's bounds and is reproducible from the Rng", "[nn][modules]") {
  Rng rng(2);
  Linear linear(64, 32, rng);
  const float bound = 1.0f / 8.0f;
  CHECK(linear.weight().value.cwiseAbs().maxCoeff() <= bound);
  CHECK(linear.weight().value.cwiseAbs().maxCoeff() > 0.9f * bound);  // fills the interval
  CHECK(linear.bias().value.cwiseAbs().maxCoeff() <= bound);
  Lstm lstm(10, 16, rng);
  CHECK(lstm.weight_ih().value.cwiseAbs().maxCoeff() <= 0.25f);
  CHECK(lstm.bias_ih().value.cwiseAbs().maxCoeff() <= 0.25f);
  Rng a(3), b(3);
  CHECK(HashParameters(MoeActor(MoeActorConfig{}, a)) == HashParameters(MoeActor(MoeActorConfig{}, b)));
  Rng c(4);
  CHECK(HashParameters(MoeActor(MoeActorConfig{}, c)) != HashParameters(MoeActor(MoeActorConfig{}, a)));
  // Across runs and machines: the Rng's distributions are the project's own, so this value only
  // changes when the initialisation, the registry order or the names change (update it then).
  Rng golden(3);
  CHECK(HashParameters(MoeActor(MoeActorConfig{}, golden)) == 0x53c6c3898571ffd1ULL);
}

TEST_CASE("MoE actor parameters are named like the torch module in docs/nn.md", "[nn][actor]") {
  Rng rng(5);
  MoeActor actor(MoeActorConfig{}, rng);
  const std::vector<std::string> expected_start = {
      "proj.weight", "proj.bias", "lstm.weight_ih_l0", "lstm.weight_hh_l0", "lstm.bias_ih_l0", "lstm.bias_hh_l0",
      "fc.weight", "fc.bias", "gate.0.weight", "gate.0.bias", "gate.2.weight", "gate.2.bias",
      "experts.0.mu.weight", "experts.0.mu.bias", "experts.0.log_sigma.weight", "experts.0.log_sigma.bias"};
  const auto names = Names(actor);
  REQUIRE(names.size() == expected_start.size() + 3 * 4);
  CHECK(std::vector<std::string>(names.begin(), names.begin() + 16) == expected_start);
  CHECK(names.back() == "experts.3.log_sigma.bias");
  // The paper's shapes: 33 -> 128 -> LSTM(128) -> 128; gate 4 -> 128 -> 4; heads 128 -> 3.
  const auto params = actor.NamedParameters();
  CHECK(params[0].parameter->shape == std::vector<std::int64_t>{128, 33});
  CHECK(params[2].parameter->shape == std::vector<std::int64_t>{512, 128});
  CHECK(params[8].parameter->shape == std::vector<std::int64_t>{128, 4});
  CHECK(params[10].parameter->shape == std::vector<std::int64_t>{4, 128});
  CHECK(params[12].parameter->shape == std::vector<std::int64_t>{3, 128});
  // Stable across constructions (Adam state and checkpoints rely on the order).
  Rng other(99);
  MoeActor again(MoeActorConfig{}, other);
  CHECK(Names(again) == names);

  MoeActorConfig single;
  single.use_moe = false;
  MoeActor head(single, rng);
  CHECK(Names(head) == std::vector<std::string>{"proj.weight", "proj.bias", "lstm.weight_ih_l0", "lstm.weight_hh_l0",
                                                "lstm.bias_ih_l0", "lstm.bias_hh_l0", "fc.weight", "fc.bias",
                                                "experts.0.mu.weight", "experts.0.mu.bias",
                                                "experts.0.log_sigma.weight", "experts.0.log_sigma.bias"});
}

TEST_CASE("MoE actor output is the gate-weighted mixture of its experts", "[nn][actor]") {
  Rng rng(6);
  MoeActor actor(TinyConfig(true), rng);
  const Index batch = 3;
  const Matrix window = RandomMatrix(rng, batch * 3, 5);
  const Matrix omega = RandomMatrix(rng, batch, 2);
  Tape tape;
  const ActorOutput out = actor.Forward(tape, tape.Constant(window), tape.Constant(omega));
  REQUIRE(out.gate.rows() == batch);
  REQUIRE(out.gate.cols() == 3);
  for (Index b = 0; b < batch; ++b) CHECK(out.gate.value().row(b).sum() == Approx(1.0f));
  // Recompute by hand from the module's parts.
  Matrix p = window * actor.proj().weight().value.transpose();
  p.rowwise() += actor.proj().bias().value.row(0);
  p = p.cwiseMax(0.0f);
  LstmWorkspace lw;
  const Matrix hl = actor.lstm().Infer(p, 3, &lw);
  Matrix h = hl * actor.fc().weight().value.transpose();
  h.rowwise() += actor.fc().bias().value.row(0);
  h = h.cwiseMax(0.0f);
  Matrix mu = Matrix::Zero(batch, 2);
  for (Index k = 0; k < 3; ++k) {
    Linear& head = actor.experts()[static_cast<std::size_t>(k)].mu;
    Matrix mk = h * head.weight().value.transpose();
    mk.rowwise() += head.bias().value.row(0);
    mu += (mk.array().colwise() * out.gate.value().col(k).array()).matrix();
  }
  CHECK(out.mu.value().isApprox(mu, 1e-5f));
  CHECK(out.log_sigma.value().maxCoeff() <= 2.0f);
  CHECK(out.log_sigma.value().minCoeff() >= -5.0f);
}

TEST_CASE("MoE actor gradients match finite differences, both variants", "[nn][actor]") {
  Rng rng(7);
  for (const bool moe : {true, false}) {
    for (const Index batch : {Index{1}, Index{3}}) {
      MoeActor actor(TinyConfig(moe), rng);
      INFO("use_moe " << moe << " batch " << batch);
      // Separate statements: the order in which function arguments are evaluated is unspecified
      // (gcc and clang differ), and the data must not depend on the compiler.
      const Matrix window = RandomMatrix(rng, batch * 3, 5);
      const Matrix omega = RandomMatrix(rng, batch, 2);
      CheckActorGradients(actor, window, omega, rng);
    }
  }
}

TEST_CASE("Actor inference without a tape equals the tape forward", "[nn][actor]") {
  Rng rng(8);
  for (const bool moe : {true, false}) {
    MoeActorConfig config;
    config.use_moe = moe;
    MoeActor actor(config, rng);
    ActorWorkspace ws;
    Tape tape;
    for (int trial = 0; trial < 3; ++trial) {
      const Matrix window = RandomMatrix(rng, config.window, config.obs_dim);
      const Matrix omega = RandomMatrix(rng, 1, config.omega_dim, 0.0, 1.0);
      tape.Reset();
      const ActorOutput out = actor.Forward(tape, tape.Constant(window), tape.Constant(omega));
      actor.Infer(window, omega, &ws);
      INFO("use_moe " << moe);
      // Same kernels in the same order; the mixture may differ in the last bit (FMA contraction).
      CHECK(ws.mu.isApprox(out.mu.value(), 1e-6f));
      CHECK(ws.log_sigma.isApprox(out.log_sigma.value(), 1e-6f));
      CHECK(ws.gate.isApprox(out.gate.value(), 1e-6f));
    }
    // A batch through Infer equals the tape on the same batch.
    const Matrix window = RandomMatrix(rng, 5 * config.window, config.obs_dim);
    const Matrix omega = RandomMatrix(rng, 5, config.omega_dim, 0.0, 1.0);
    tape.Reset();
    const ActorOutput out = actor.Forward(tape, tape.Constant(window), tape.Constant(omega));
    actor.Infer(window, omega, &ws);
    CHECK(ws.mu.isApprox(out.mu.value(), 1e-6f));
    CHECK(ws.log_sigma.isApprox(out.log_sigma.value(), 1e-6f));
  }
}

TEST_CASE("Actor rejects inputs of the wrong size", "[nn][actor]") {
  Rng rng(9);
  MoeActor actor(TinyConfig(true), rng);
  ActorWorkspace ws;
  REQUIRE_THROWS_WITH(actor.Infer(Matrix::Zero(4, 5), Matrix::Zero(1, 2), &ws), Catch::Contains("window is 4x5"));
  REQUIRE_THROWS_WITH(actor.Infer(Matrix::Zero(3, 5), Matrix::Zero(1, 3), &ws), Catch::Contains("omega is 1x3"));
  MoeActorConfig bad = TinyConfig(true);
  bad.num_experts = 0;
  REQUIRE_THROWS_WITH(MoeActor(bad, rng), Catch::Contains("num_experts"));
}

TEST_CASE("Mlp inference equals the tape forward, the critic's shapes build", "[nn][modules]") {
  Rng rng(10);
  // Centralised critic (SPEC S9) for 3 agents: MLP(3*33 + 3*3 -> 128 -> 128 -> 1).
  Mlp critic({3 * 33 + 3 * 3, 128, 128, 1}, rng);
  const Matrix x = RandomMatrix(rng, 7, 108);
  Tape tape;
  const Var q = critic.Forward(tape, tape.Constant(x));
  MlpWorkspace ws;
  const Matrix& qi = critic.Infer(x, &ws);
  REQUIRE(q.rows() == 7);
  REQUIRE(q.cols() == 1);
  CHECK(qi.isApprox(q.value(), 1e-6f));
  CHECK(coopnav::nn::test::CheckGradients(
      "Mlp", [&](Tape& t, const std::vector<Var>& v) { return critic.Forward(t, v[0]); },
      {RandomMatrix(rng, 2, 108)}, 3) == "");
}

TEST_CASE("A frozen Mlp gives the same values and input gradient and forms no parameter gradient", "[nn][modules]") {
  Rng rng(11);
  Mlp mlp({9, 12, 12, 2}, rng);
  const Matrix x = RandomMatrix(rng, 6, 9);
  Tape trained, frozen;
  const Var xt = trained.Variable(x), xf = frozen.Variable(x);
  const Var yt = mlp.Forward(trained, xt), yf = mlp.Forward(frozen, xf, ParamUse::kFrozen);
  trained.Backward(Sum(Square(yt)));
  for (Parameter* p : mlp.Parameters()) {
    CHECK(p->grad.cwiseAbs().maxCoeff() > 0.0f);  // the trainable pass formed them
    p->grad.setZero();
  }
  frozen.Backward(Sum(Square(yf)));
  // The same ops in the same order on the input's path: the same bits.
  CHECK(yf.value() == yt.value());
  CHECK(xf.grad() == xt.grad());
  for (Parameter* p : mlp.Parameters()) CHECK(p->grad.isZero(0.0f));
}
