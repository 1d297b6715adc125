#include <catch2/catch.hpp>

#include <cmath>

#include "coopnav/core/error.hpp"
#include "coopnav/nn/moe_actor.hpp"
#include "coopnav/nn/ops.hpp"
#include "coopnav/nn/optim.hpp"
#include "nn/gradcheck.hpp"  // libcoopnav/src/nn

using namespace coopnav::nn;
using coopnav::Rng;
using coopnav::nn::test::RandomMatrix;

TEST_CASE("Adam's first two steps match a hand computation", "[nn][adam]") {
  Parameter p(1, 2, {2});
  p.value << 1.0f, -2.0f;
  AdamConfig config;
  config.learning_rate = 0.1f;
  Adam adam({{"p", &p}}, config);
  p.grad << 0.5f, 0.1f;
  CHECK(adam.Step() == Approx(std::sqrt(0.26f)));
  // Step 1: the bias-corrected moments are g and g^2, so the step is lr * g / (|g| + eps).
  CHECK(p.value(0, 0) == Approx(0.9f).epsilon(1e-6));
  CHECK(p.value(0, 1) == Approx(-2.1f).epsilon(1e-6));
  // Step 2, written out in double from the paper's Algorithm 1 (Kingma & Ba).
  const double g1[2] = {0.5, 0.1}, g2[2] = {-0.5, 0.3};
  const double start[2] = {0.9, -2.1};
  p.grad << -0.5f, 0.3f;
  adam.Step();
  for (int i = 0; i < 2; ++i) {
    const double m = 0.9 * (0.1 * g1[i]) + 0.1 * g2[i];
    const double v = 0.999 * (0.001 * g1[i] * g1[i]) + 0.001 * g2[i] * g2[i];
    const double m_hat = m / (1 - 0.9 * 0.9), v_hat = v / (1 - 0.999 * 0.999);
    const double expected = start[i] - 0.1 * m_hat / (std::sqrt(v_hat) + 1e-8);
    CHECK(p.value(0, i) == Approx(expected).epsilon(1e-5));
  }
  CHECK(adam.step_count() == 2);
  adam.ZeroGrad();
  CHECK(p.grad.isZero());
}

TEST_CASE("Adam clips the global gradient norm like clip_grad_norm_", "[nn][adam]") {
  Parameter a(1, 1, {1}), b(1, 1, {1});
  AdamConfig config;
  config.max_grad_norm = 1.0f;
  Adam adam({{"a", &a}, {"b", &b}}, config);
  a.grad << 3.0f;
  b.grad << 4.0f;
  CHECK(adam.Step() == Approx(5.0f));
  CHECK(a.grad(0, 0) == Approx(0.6f).epsilon(1e-5));
  CHECK(b.grad(0, 0) == Approx(0.8f).epsilon(1e-5));
  // Below the limit nothing changes.
  a.grad << 0.3f;
  b.grad << 0.4f;
  adam.Step();
  CHECK(a.grad(0, 0) == 0.3f);
  AdamConfig bad;
  bad.beta1 = 1.0f;
  REQUIRE_THROWS_WITH(Adam({{"a", &a}}, bad), Catch::Contains("beta1"));
}

TEST_CASE("Adam state round-trips and resumes identically", "[nn][adam]") {
  Rng rng(31);
  MoeActorConfig config;
  config.hidden = 8;
  config.window = 2;
  MoeActor actor(config, rng);
  MoeActor copy = actor;
  Adam adam(actor.NamedParameters(), AdamConfig{});
  Adam adam_copy(copy.NamedParameters(), AdamConfig{});
  const Matrix window = RandomMatrix(rng, 4 * config.window, config.obs_dim);
  const Matrix omega = RandomMatrix(rng, 4, config.omega_dim);
  auto step = [&](MoeActor& net, Adam& opt) {
    Tape tape;
    const ActorOutput out = net.Forward(tape, tape.Constant(window), tape.Constant(omega));
    opt.ZeroGrad();
    tape.Backward(Mean(Square(out.mu)) + Mean(out.log_sigma));
    opt.Step();
  };
  step(actor, adam);
  step(actor, adam);
  // Resume the copy from a checkpoint of the first network and its optimiser.
  TensorMap checkpoint = ModuleTensors(actor, "actor.");
  for (auto& [k, v] : adam.StateTensors("adam.")) checkpoint[k] = v;
  const SafetensorsContents loaded = DecodeSafetensors(EncodeSafetensors(checkpoint), "mem");
  AssignModuleTensors(loaded.tensors, "actor.", "mem", &copy);
  adam_copy.LoadStateTensors(loaded.tensors, "adam.", "mem");
  CHECK(adam_copy.step_count() == 2);
  CHECK(loaded.tensors.count("adam.exp_avg.lstm.weight_hh_l0") == 1);
  step(actor, adam);
  step(copy, adam_copy);
  CHECK(HashParameters(actor) == HashParameters(copy));
  TensorMap missing = loaded.tensors;
  missing.erase("adam.exp_avg_sq.fc.bias");
  REQUIRE_THROWS_WITH(adam_copy.LoadStateTensors(missing, "adam.", "ckpt.safetensors"),
                      Catch::Contains("ckpt.safetensors") && Catch::Contains("adam.exp_avg_sq.fc.bias"));
}

TEST_CASE("Adam refuses a NaN or Inf gradient and leaves parameters, moments and step untouched", "[nn][adam][nonfinite]") {
  const float bad = GENERATE(NAN, INFINITY, -INFINITY);
  Parameter a(1, 2, {2}), b(2, 1, {2});
  a.value << 1.0f, -2.0f;
  b.value << 0.5f, 3.0f;
  AdamConfig config;
  config.max_grad_norm = 1.0f;  // clipping must not run (it would scale the good gradient)
  Adam adam({{"a", &a}, {"b", &b}}, config);
  a.grad << 0.5f, 0.1f;
  b.grad << -0.2f, 0.3f;
  adam.Step();  // one good step, so the moments are non-zero
  const TensorMap before = adam.StateTensors("adam.");
  const Matrix a_before = a.value, b_before = b.value;
  a.grad << 0.25f, -0.5f;
  b.grad << bad, 0.1f;
  CHECK_FALSE(std::isfinite(adam.Step()));
  CHECK(adam.FirstNonFiniteGradient() == "b");
  CHECK(adam.step_count() == 1);
  CHECK(a.value == a_before);  // bitwise: Eigen's == compares every coefficient exactly
  CHECK(b.value == b_before);
  CHECK(a.grad(0, 0) == 0.25f);  // not clipped either
  for (const auto& [name, t] : adam.StateTensors("adam.")) CHECK(t.data == before.at(name).data);
  // The next finite gradient is applied as usual.
  adam.ZeroGrad();
  CHECK(adam.FirstNonFiniteGradient().empty());
  a.grad << 0.1f, 0.1f;
  CHECK(std::isfinite(adam.Step()));
  CHECK(adam.step_count() == 2);
  CHECK(a.value != a_before);
}

TEST_CASE("Polyak averaging moves the target by tau", "[nn][polyak]") {
  Rng rng(32);
  Mlp online({3, 4, 1}, rng);
  Mlp target({3, 4, 1}, rng);
  const Mlp before = target;
  PolyakUpdate(online, 0.1f, &target);
  const auto o = online.NamedParameters();
  const auto t = target.NamedParameters();
  const auto b = before.NamedParameters();
  for (std::size_t k = 0; k < o.size(); ++k) {
    const Matrix expected = 0.9f * b[k].parameter->value + 0.1f * o[k].parameter->value;
    CHECK(t[k].parameter->value.isApprox(expected, 1e-6f));
  }
  PolyakUpdate(online, 1.0f, &target);
  CHECK(HashParameters(target) == HashParameters(online));
  Mlp other({3, 5, 1}, rng);
  REQUIRE_THROWS_WITH(PolyakUpdate(online, 0.5f, &other), Catch::Contains("0.weight"));
}
