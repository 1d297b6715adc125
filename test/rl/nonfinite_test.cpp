// Non-finite guards of the MASAC and MAPPO updates (docs/reliability.md, section 5): a NaN or Inf
// in an input, a loss or a gradient is reported by the same update, and the optimiser steps it
// touches are refused before they are applied (parameters and Adam moments bitwise unchanged).
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <string>

#include "coopnav/obs/layout.hpp"
#include "coopnav/rl/mappo.hpp"
#include "coopnav/rl/masac.hpp"
#include "coopnav/rl/replay_buffer.hpp"

using coopnav::RlMatrix;
using coopnav::nn::TensorMap;
using Catch::Matchers::Contains;

namespace {

coopnav::MasacConfig TinyMasac() {
  coopnav::MasacConfig c;
  c.window = 2;
  c.hidden = 4;
  c.num_experts = 2;
  c.critic_hidden = 5;
  c.batch_size = 4;
  c.bc_batch_size = 2;
  return c;
}

// Random team steps of 2 agents in episodes of 6 steps, sampled from a real replay buffer.
coopnav::ReplayBatch SampleBatch(int window, int batch_size) {
  coopnav::Rng rng(11);
  coopnav::ReplayBuffer replay(64, 2, window);
  RlMatrix obs(2, coopnav::kObsDim), next(2, coopnav::kObsDim), act(2, coopnav::kActionDim);
  for (int t = 0; t < 18; ++t) {
    for (int k = 0; k < obs.size(); ++k) obs.data()[k] = static_cast<float>(rng.Uniform());
    for (int k = 0; k < next.size(); ++k) next.data()[k] = static_cast<float>(rng.Uniform());
    for (int k = 0; k < act.size(); ++k) act.data()[k] = static_cast<float>(rng.Uniform(-1, 1));
    coopnav::TeamStep s;
    s.obs = &obs;
    s.next_obs = &next;
    s.action = &act;
    s.reward = static_cast<float>(rng.Uniform(-1, 1));
    s.done = t % 6 == 5;
    s.episode_start = t % 6 == 0;
    replay.Add(s);
  }
  coopnav::ReplayBatch batch;
  replay.Sample(batch_size, rng, &batch);
  return batch;
}

coopnav::BcBatch SomeBc(int window) {
  coopnav::Rng rng(12);
  coopnav::BcBatch bc;
  bc.beta = 0.5f;
  for (int i = 0; i < 2; ++i) {
    RlMatrix w(2 * window, coopnav::kObsDim), a(2, coopnav::kActionDim), weight = RlMatrix::Constant(2, 1, 0.5f);
    for (int k = 0; k < w.size(); ++k) w.data()[k] = static_cast<float>(rng.Uniform());
    for (int k = 0; k < a.size(); ++k) a.data()[k] = static_cast<float>(rng.Uniform(-1, 1));
    bc.windows.push_back(w);
    bc.actions.push_back(a);
    bc.weights.push_back(weight);
  }
  return bc;
}

// Every tensor whose name starts with one of `prefixes` (all when empty) and is not an RNG state.
// (The RNG streams are compared separately: a step refused after the next-action draws has
// consumed them, which is not a change of the network.)
void CheckUnchanged(const TensorMap& before, const TensorMap& after, bool include_rng) {
  REQUIRE(before.size() == after.size());
  int compared = 0;
  for (const auto& [name, t] : before) {
    const bool rng = name.size() >= 3 && name.compare(name.size() - 3, 3, "rng") == 0;
    if (rng && !include_rng) continue;
    INFO(name);
    CHECK(after.at(name).data == t.data);  // std::vector<float> ==: bitwise for finite values
    ++compared;
  }
  CHECK(compared > 10);
}

bool Same(const TensorMap& a, const TensorMap& b, const std::string& prefix) {
  for (const auto& [name, t] : a)
    if (name.rfind(prefix, 0) == 0 && b.at(name).data != t.data) return false;
  return true;
}

}  // namespace

TEST_CASE("A NaN or Inf in any MASAC update input skips the update before anything changes", "[rl][masac][nonfinite]") {
  const coopnav::MasacConfig cfg = TinyMasac();
  const coopnav::ReplayBatch good = SampleBatch(cfg.window, 4);
  const coopnav::BcBatch good_bc = SomeBc(cfg.window);
  const float bad = GENERATE(NAN, INFINITY, -INFINITY);
  struct Case {
    const char* what;
    std::string expected;
  };
  // Windows are (B*K x 33): row 5 = sample 2, window step 1; column 4 is a velocity entry.
  const Case c = GENERATE(values<Case>({
      {"windows", "batch.windows of agent 1: sample 2, window step 1, observation index 4 (velocity)"},
      {"next_windows", "batch.next_windows of agent 0: sample 0, window step 0, observation index 30 (omega)"},
      {"state", "batch.state: sample 3, agent 1 observation index 7 (lidar)"},
      {"next_state", "batch.next_state: sample 1, agent 0 observation index 0 (goal)"},
      {"actions", "batch.actions: sample 2, agent 1 action component 2"},
      {"reward", "batch.reward: row 3, column 0"},
      {"bc", "bc.actions of agent 0: row 1, column 1"},
  }));
  coopnav::ReplayBatch batch = good;
  coopnav::BcBatch bc = good_bc;
  const std::string w(c.what);
  if (w == "windows") batch.windows[1](5, 4) = bad;
  if (w == "next_windows") batch.next_windows[0](0, 30) = bad;
  if (w == "state") batch.state(3, coopnav::kObsDim + 7) = bad;
  if (w == "next_state") batch.next_state(1, 0) = bad;
  if (w == "actions") batch.actions(2, coopnav::kActionDim + 2) = bad;
  if (w == "reward") batch.reward(3, 0) = bad;
  if (w == "bc") bc.actions[0](1, 1) = bad;

  coopnav::Rng rng(5);
  coopnav::MasacLearner learner(cfg, 2, rng);
  const TensorMap before = learner.StateTensors();
  const coopnav::UpdateStats s = learner.Update(batch, &bc);
  CHECK(s.skipped);
  CHECK_THAT(s.nonfinite, Contains(c.expected));
  // Nothing at all changed, not even the RNG streams.
  CheckUnchanged(before, learner.StateTensors(), /*include_rng=*/true);

  // So the next finite update is exactly the one a fresh learner makes.
  coopnav::Rng rng2(5);
  coopnav::MasacLearner fresh(cfg, 2, rng2);
  const coopnav::UpdateStats a = learner.Update(good, &good_bc), b = fresh.Update(good, &good_bc);
  CHECK(a.nonfinite.empty());
  CHECK_FALSE(a.skipped);
  CHECK(a.critic_loss == b.critic_loss);
  CheckUnchanged(fresh.StateTensors(), learner.StateTensors(), true);
  CHECK_FALSE(Same(before, learner.StateTensors(), "critic."));  // and it did change the networks
}

TEST_CASE("A non-finite MASAC critic loss or gradient skips the update before the critic step", "[rl][masac][nonfinite]") {
  const coopnav::MasacConfig cfg = TinyMasac();
  coopnav::ReplayBatch batch = SampleBatch(cfg.window, 4);
  coopnav::Rng rng(5);
  coopnav::MasacLearner learner(cfg, 2, rng);
  const TensorMap before = learner.StateTensors();
  std::string expected;
  SECTION("loss: a finite but absurd reward overflows the squared error") {
    batch.reward(0, 0) = 3e38f;  // (Q - y)^2 ~ 1e77 is +inf in float32
    expected = "critic loss = inf";
  }
  SECTION("gradient: a NaN written into one critic gradient") {
    learner.set_gradient_hook([](const std::string& step, const std::vector<coopnav::nn::NamedParameter>& params) {
      if (step == "critic") params[3].parameter->grad(0, 0) = NAN;
    });
    expected = "critic gradient of " + learner.critic().NamedParameters()[3].name;
  }
  const coopnav::UpdateStats s = learner.Update(batch);
  CHECK(s.skipped);
  CHECK(s.nonfinite == expected);
  CheckUnchanged(before, learner.StateTensors(), /*include_rng=*/false);
}

TEST_CASE("A non-finite actor gradient refuses that agent's actor and temperature steps only", "[rl][masac][nonfinite]") {
  const int threads = GENERATE(1, 2);
  coopnav::MasacConfig cfg = TinyMasac();
  cfg.threads = threads;
  const coopnav::ReplayBatch batch = SampleBatch(cfg.window, 4);
  coopnav::Rng rng(5);
  coopnav::MasacLearner learner(cfg, 2, rng);
  learner.set_gradient_hook([](const std::string& step, const std::vector<coopnav::nn::NamedParameter>& params) {
    if (step == "agent1.actor") params.back().parameter->grad(0, 0) = INFINITY;
  });
  const TensorMap before = learner.StateTensors();
  const float log_alpha1 = learner.log_alpha(1);
  const coopnav::UpdateStats s = learner.Update(batch);
  CHECK_FALSE(s.skipped);
  CHECK_THAT(s.nonfinite, Contains("agent1.actor gradient of"));
  CHECK(s.nonfinite.find("agent0") == std::string::npos);
  const TensorMap after = learner.StateTensors();
  for (const char* p : {"agent1.actor.", "agent1.actor_adam.", "agent1.alpha_adam.", "agent1.log_alpha"}) {
    INFO(p);
    CHECK(Same(before, after, p));
  }
  CHECK(learner.log_alpha(1) == log_alpha1);
  for (const char* p : {"agent0.actor.", "agent0.log_alpha", "critic.", "critic_adam.", "critic_target."}) {
    INFO(p);
    CHECK_FALSE(Same(before, after, p));
  }
}

namespace {

// Two whole episodes (12 steps) of random rollout for 2 agents; `poison` edits step 3's inputs.
void FillRollout(coopnav::MappoRolloutBuffer* buffer, const std::function<void(int, RlMatrix*, float*)>& poison) {
  coopnav::Rng rng(21);
  RlMatrix obs(2, coopnav::kObsDim), next(2, coopnav::kObsDim), u(2, 3), lp(2, 1);
  std::vector<char> active{1, 1};
  for (int t = 0; t < 12; ++t) {
    for (int k = 0; k < obs.size(); ++k) obs.data()[k] = static_cast<float>(rng.Uniform(-1, 1));
    for (int k = 0; k < next.size(); ++k) next.data()[k] = static_cast<float>(rng.Uniform(-1, 1));
    for (int k = 0; k < u.size(); ++k) u.data()[k] = static_cast<float>(rng.Normal());
    lp.setConstant(-3.0f);
    float reward = static_cast<float>(rng.Uniform(-1, 1));
    if (poison) poison(t, &obs, &reward);
    buffer->Add({&obs, &next, &u, &lp, &active, reward, t == 5, t == 5 || t == 11});
  }
}

coopnav::MappoConfig TinyMappo() {
  coopnav::MappoConfig c;
  c.hidden = 8;
  c.critic_hidden = 8;
  c.shared_actor = false;
  c.epochs = 2;
  c.num_minibatches = 2;
  return c;
}

}  // namespace

TEST_CASE("A NaN or Inf in a MAPPO rollout skips the update before anything changes", "[rl][mappo][nonfinite]") {
  const float bad = GENERATE(NAN, INFINITY);
  coopnav::MappoRolloutBuffer buffer(2);
  std::string expected;
  SECTION("observation") {
    FillRollout(&buffer, [bad](int t, RlMatrix* obs, float*) {
      if (t == 3) (*obs)(1, 2) = bad;
    });
    expected = "rollout.states: sample 3, agent 1 observation index 2 (goal)";
  }
  SECTION("reward") {
    FillRollout(&buffer, [bad](int t, RlMatrix*, float* r) {
      if (t == 3) *r = bad;
    });
    expected = "rollout.rewards: step 3";
  }
  coopnav::Rng rng(3);
  coopnav::MappoLearner learner(TinyMappo(), 2, rng);
  const TensorMap before = learner.StateTensors();
  const coopnav::MappoUpdateStats s = learner.Update(buffer);
  CHECK(s.skipped);
  CHECK_THAT(s.nonfinite, Contains(expected));
  CheckUnchanged(before, learner.StateTensors(), /*include_rng=*/true);
  CHECK(learner.updates() == 0);
}

TEST_CASE("A non-finite MAPPO gradient stops the update before that step", "[rl][mappo][nonfinite]") {
  coopnav::MappoRolloutBuffer buffer(2);
  FillRollout(&buffer, {});
  coopnav::Rng rng(3);
  coopnav::MappoLearner learner(TinyMappo(), 2, rng);
  const TensorMap before = learner.StateTensors();
  SECTION("the first critic step: nothing is applied") {
    learner.set_gradient_hook([](const std::string& step, const std::vector<coopnav::nn::NamedParameter>& params) {
      if (step == "critic") params[0].parameter->grad(0, 0) = NAN;
    });
    const coopnav::MappoUpdateStats s = learner.Update(buffer);
    CHECK(s.skipped);
    CHECK_THAT(s.nonfinite, Contains("critic gradient of"));
    CheckUnchanged(before, learner.StateTensors(), /*include_rng=*/false);
  }
  SECTION("actor 1's first step: the critic step before it stays, actor 1 is untouched") {
    learner.set_gradient_hook([](const std::string& step, const std::vector<coopnav::nn::NamedParameter>& params) {
      if (step == "actor1") params.back().parameter->grad(0, 1) = -INFINITY;
    });
    const coopnav::MappoUpdateStats s = learner.Update(buffer);
    CHECK_FALSE(s.skipped);
    CHECK(s.nonfinite == "actor1 gradient of log_std");
    const TensorMap after = learner.StateTensors();
    CHECK(Same(before, after, "actor1."));
    CHECK(Same(before, after, "actor_adam1."));
    CHECK(Same(before, after, "log_std1"));
    CHECK_FALSE(Same(before, after, "critic."));
    CHECK_FALSE(Same(before, after, "actor0."));
  }
}
