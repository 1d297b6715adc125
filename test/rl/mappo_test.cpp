// MAPPO baseline (rl/mappo.hpp, train/mappo_trainer.hpp): config parsing, GAE, the clipped
// losses and their gradients on hand values, the Gaussian and squash log-probabilities,
// determinism and checkpoints, a fast learning sanity test and a short real run on maze_01.
#include "support/point_mass.hpp"
#include "coopnav/rl/mappo.hpp"

#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/nn/ops.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/rollout.hpp"
#include "coopnav/train/mappo_trainer.hpp"

using coopnav::RlMatrix;
using coopnav::nn::Matrix;
using Catch::Matchers::Contains;

namespace {

Matrix Col(std::initializer_list<float> v) {
  Matrix m(static_cast<Eigen::Index>(v.size()), 1);
  Eigen::Index k = 0;
  for (float x : v) m(k++, 0) = x;
  return m;
}

std::string TempDir(const std::string& name) {
  const std::string dir = (std::filesystem::temp_directory_path() / ("coopnav_mappo_" + name)).string();
  std::filesystem::remove_all(dir);
  return dir;
}

// A fixed random rollout of whole episodes for `n` agents (two episodes: terminal, truncated).
void FillRandomRollout(int n, std::uint64_t seed, coopnav::MappoRolloutBuffer* buffer) {
  coopnav::Rng rng(seed);
  RlMatrix obs(n, coopnav::kObsDim), next(n, coopnav::kObsDim), u(n, 3), lp(n, 1);
  std::vector<char> active(static_cast<std::size_t>(n), 1);
  for (int t = 0; t < 24; ++t) {
    for (int i = 0; i < obs.size(); ++i) obs.data()[i] = static_cast<float>(rng.Uniform(-1, 1));
    for (int i = 0; i < next.size(); ++i) next.data()[i] = static_cast<float>(rng.Uniform(-1, 1));
    for (int i = 0; i < u.size(); ++i) u.data()[i] = static_cast<float>(rng.Normal());
    for (int i = 0; i < n; ++i) lp(i, 0) = static_cast<float>(-3.0 + rng.Uniform(-0.5, 0.5));
    if (n > 1) active[1] = t < 5 || t >= 12;  // agent 1 arrives during the first episode
    coopnav::MappoStep s;
    s.obs = &obs;
    s.next_obs = &next;
    s.raw_action = &u;
    s.log_prob = &lp;
    s.active = &active;
    s.reward = static_cast<float>(rng.Uniform(-1, 3));
    s.terminated = t == 11;
    s.end = t == 11 || t == 23;
    buffer->Add(s);
  }
}

}  // namespace

TEST_CASE("MappoConfig has documented defaults and strict parsing", "[rl][mappo]") {
  const coopnav::MappoConfig d;
  CHECK(d.hidden == 64);
  CHECK(d.clip_ratio == Approx(0.2));
  CHECK(d.gae_lambda == Approx(0.95));
  CHECK(d.shared_actor);
  CHECK_FALSE(d.recurrent);
  CHECK(d.window == 16);
  CHECK(d.chunk_length == 10);
  CHECK_FALSE(d.value_norm);
  const coopnav::MappoConfig c = coopnav::ParseMappoConfig(R"({"hidden": 32, "epochs": 3, "shared_actor": false})", "t.json");
  CHECK(c.hidden == 32);
  CHECK(c.epochs == 3);
  CHECK_FALSE(c.shared_actor);
  CHECK(c.gamma == Approx(0.99));
  CHECK_THROWS_WITH(coopnav::ParseMappoConfig(R"({"hiden": 32})", "t.json"), Contains("t.json") && Contains("hiden"));
  CHECK_THROWS_WITH(coopnav::ParseMappoConfig(R"({"clip_ratio": 1.5})", "t.json"), Contains("/clip_ratio"));
  CHECK_THROWS_WITH(coopnav::ParseMappoConfig(R"({"epochs": 0})", "t.json"), Contains("/epochs"));
  // Round trip of every field.
  const coopnav::MappoConfig back = coopnav::ParseMappoConfig(coopnav::MappoConfigToJson(c), "back.json");
  CHECK(coopnav::MappoConfigToJson(back) == coopnav::MappoConfigToJson(c));
  // The shipped config parses, and says which algorithm it is.
  const std::string path = std::string(COOPNAV_SOURCE_DIR) + "/data/configs/mappo.json";
  const coopnav::MappoTrainConfig t = coopnav::LoadMappoTrainConfig(path);
  CHECK_FALSE(t.task.intervention.enabled);
  CHECK_FALSE(t.eval.intervention);
  // As its authors ship it: recurrent over the environment's window, value normalisation.
  CHECK(t.rl.recurrent);
  CHECK(t.rl.value_norm);
  CHECK(t.rl.window == t.task.obs.history);
  CHECK_THROWS_WITH(coopnav::ParseMappoTrainConfig(R"({"obs": {"history": 8}, "rl": {"recurrent": true}})", "w.json"),
                    Contains("w.json") && Contains("/rl") && Contains("window (16) must equal obs.history (8)"));
  CHECK_NOTHROW(coopnav::ParseMappoTrainConfig(R"({"obs": {"history": 8}, "rl": {"recurrent": false}})", "w.json"));
  CHECK_THROWS_WITH(coopnav::ParseMappoConfig(R"({"chunk_length": 0})", "t.json"), Contains("/chunk_length"));
  CHECK(coopnav::TrainConfigAlgorithm(coopnav::ReadFile(path), path) == "mappo");
  CHECK(coopnav::TrainConfigAlgorithm(R"({"seed": 1})", "m.json") == "masac");
  CHECK_THROWS_WITH(coopnav::TrainConfigAlgorithm(R"({"algorithm": "ppo"})", "m.json"), Contains("/algorithm"));
  CHECK_THROWS_WITH(coopnav::ParseMappoTrainConfig(R"({"eval": {"every": 3}})", "m.json"), Contains("every"));
  const coopnav::MappoTrainConfig rt =
      coopnav::ParseMappoTrainConfig(coopnav::MappoTrainConfigToJson(t), "rt.json");
  CHECK(coopnav::MappoTrainConfigToJson(rt) == coopnav::MappoTrainConfigToJson(t));
}

TEST_CASE("ComputeGae matches a hand-computed sequence with a terminal and a truncation", "[rl][mappo]") {
  // Episode A: steps 0-2, terminal at 2 (its next value 9 must be ignored).
  // Episode B: steps 3-4, truncated at 4 (bootstraps from V(s_T) = 4).
  // gamma 0.9, lambda 0.5, so gamma lambda = 0.45:
  //   t4: delta = 3 + 0.9*4 - 1 = 5.6                  A = 5.6
  //   t3: delta = 1 + 0.9*1 - 2 = -0.1                 A = -0.1 + 0.45*5.6 = 2.42
  //   t2: delta = 2 - 1.5 = 0.5 (terminal)             A = 0.5
  //   t1: delta = 0 + 0.9*1.5 - 1 = 0.35               A = 0.35 + 0.45*0.5 = 0.575
  //   t0: delta = 1 + 0.9*1 - 0.5 = 1.4                A = 1.4 + 0.45*0.575 = 1.65875
  const std::vector<float> rewards{1, 0, 2, 1, 3}, values{0.5f, 1.0f, 1.5f, 2.0f, 1.0f},
      next_values{1.0f, 1.5f, 9.0f, 1.0f, 4.0f};
  const std::vector<char> terminated{0, 0, 1, 0, 0}, ends{0, 0, 1, 0, 1};
  std::vector<float> adv, ret;
  coopnav::ComputeGae(rewards, values, next_values, terminated, ends, 0.9f, 0.5f, &adv, &ret);
  const std::vector<double> want{1.65875, 0.575, 0.5, 2.42, 5.6};
  for (int t = 0; t < 5; ++t) {
    CHECK(adv[t] == Approx(want[t]).margin(1e-6));
    CHECK(ret[t] == Approx(want[t] + values[t]).margin(1e-6));
  }
  // lambda = 1, gamma = 1, terminal at the end: A_t + V_t is the undiscounted return to go,
  // whatever the values (they telescope away).
  coopnav::ComputeGae({1, 1, 1}, {4, -2, 7}, {-2, 7, 5}, {0, 0, 1}, {0, 0, 1}, 1.0f, 1.0f, &adv, &ret);
  CHECK(ret[0] == Approx(3.0));
  CHECK(ret[2] == Approx(1.0));
  CHECK_THROWS_AS(coopnav::ComputeGae({1}, {0}, {0}, {0}, {0}, 0.9f, 0.9f, &adv, &ret), coopnav::Error);
}

TEST_CASE("The clipped surrogate loss and its gradient on hand values", "[rl][mappo]") {
  coopnav::nn::Tape tape;
  // ratios 1.5, 0.5, 0.5, 1.1 with advantages +2, +1, -1, -1 and clip 0.2:
  //   row 0: min(3.0, 1.2*2 = 2.4) = 2.4 clipped      -> zero gradient
  //   row 1: min(0.5, 0.8) = 0.5 unclipped            -> d/dlp = -ratio*A/B = -0.125
  //   row 2: min(-0.5, -0.8) = -0.8 clipped           -> zero gradient
  //   row 3: min(-1.1, -1.1) tie, inside the interval  -> -ratio*A/B = +0.275
  const Matrix old = Col({-1.0f, -2.0f, 0.5f, 0.0f});
  Matrix lp = old;
  lp(0, 0) += std::log(1.5f);
  lp(1, 0) += std::log(0.5f);
  lp(2, 0) += std::log(0.5f);
  lp(3, 0) += std::log(1.1f);
  const coopnav::nn::Var lp_var = tape.Variable(lp);
  const coopnav::nn::Var loss = coopnav::ClippedSurrogateLoss(tape, lp_var, old, Col({2, 1, -1, -1}), 0.2f);
  CHECK(loss.value()(0, 0) == Approx(-(2.4 + 0.5 - 0.8 - 1.1) / 4).margin(1e-6));
  tape.Backward(loss);
  const Matrix& g = lp_var.grad();
  CHECK(g(0, 0) == 0.0f);
  CHECK(g(1, 0) == Approx(-0.125).margin(1e-6));
  CHECK(g(2, 0) == 0.0f);
  CHECK(g(3, 0) == Approx(0.275).margin(1e-6));
}

TEST_CASE("Value clipping on hand values, with zero gradient where the clipped error wins", "[rl][mappo]") {
  coopnav::nn::Tape tape;
  // c = 0.2, V_old = 0.5, R = 1:
  //   V = 1.0: e1 = 0, clipped V = 0.7, e2 = 0.09 -> max is the clipped error -> gradient 0
  //   V = 0.6: inside the clip, e1 = e2 = 0.16     -> gradient (V - R) / B
  //   V = 0.0: e1 = 1, clipped V = 0.3, e2 = 0.49 -> max is e1 -> gradient (V - R) / B
  const coopnav::nn::Var v = tape.Variable(Col({1.0f, 0.6f, 0.0f}));
  const coopnav::nn::Var loss = coopnav::ClippedValueLoss(tape, v, Col({0.5f, 0.5f, 0.5f}), Col({1, 1, 1}), 0.2f);
  CHECK(loss.value()(0, 0) == Approx(0.5 * (0.09 + 0.16 + 1.0) / 3).margin(1e-6));
  tape.Backward(loss);
  CHECK(v.grad()(0, 0) == 0.0f);
  CHECK(v.grad()(1, 0) == Approx(-0.4 / 3).margin(1e-6));
  CHECK(v.grad()(2, 0) == Approx(-1.0 / 3).margin(1e-6));
  // Off: plain 0.5 MSE.
  coopnav::nn::Tape tape2;
  const coopnav::nn::Var v2 = tape2.Variable(Col({1.0f, 0.6f, 0.0f}));
  const coopnav::nn::Var l2 = coopnav::ClippedValueLoss(tape2, v2, Col({0.5f, 0.5f, 0.5f}), Col({1, 1, 1}), 0.0f);
  CHECK(l2.value()(0, 0) == Approx(0.5 * (0.0 + 0.16 + 1.0) / 3).margin(1e-6));
}

TEST_CASE("Gaussian and tanh-squash log-probabilities match hand values", "[rl][mappo]") {
  coopnav::nn::Tape tape;
  Matrix u(1, 3), mu(1, 3), ls(1, 3);
  u << 0.5f, -1.0f, 0.0f;
  mu << 0.0f, 0.0f, 0.2f;
  ls << 0.0f, std::log(2.0f), -1.0f;
  // sum_j -((u - mu) / sigma)^2 / 2 - log sigma - log(2 pi) / 2, by hand (python, double).
  const coopnav::nn::Var lp = coopnav::GaussianLogProb(tape, u, tape.Constant(mu), tape.Constant(ls));
  CHECK(lp.value()(0, 0) == Approx(-2.8477439021525766).margin(1e-5));
  // -sum_j log(1 - tanh(u_j)^2)
  Matrix sq;
  coopnav::SquashCorrection(u, &sq);
  CHECK(sq(0, 0) == Approx(1.1077906748826094).margin(1e-5));
  Matrix big(1, 1);
  big << 30.0f;  // tanh saturates in float; the stable form does not
  coopnav::SquashCorrection(big, &sq);
  CHECK(sq(0, 0) == Approx(-2.0 * (std::log(2.0) - 30.0)).margin(1e-3));

  // The learner's acting log-prob equals the tape log-density of its raw sample.
  coopnav::MappoConfig cfg;
  cfg.hidden = 8;
  cfg.critic_hidden = 8;
  coopnav::Rng rng(4);
  coopnav::MappoLearner learner(cfg, 2, rng);
  RlMatrix obs = RlMatrix::Random(2, coopnav::kObsDim), a, raw, alp;
  learner.Act(obs, false, &a, &raw, &alp);
  RlMatrix views;
  coopnav::MappoViews(obs, &views);
  coopnav::nn::Tape t2;
  const coopnav::nn::Var mu2 = learner.actor(0).Forward(t2, t2.Constant(views));
  const coopnav::nn::Var lp2 = coopnav::GaussianLogProb(t2, raw, mu2, t2.Param(&learner.log_std(0)));
  for (int i = 0; i < 2; ++i) {
    CHECK(lp2.value()(i, 0) == Approx(alp(i, 0)).margin(1e-4));
    for (int j = 0; j < 3; ++j) CHECK(a(i, j) == Approx(std::tanh(raw(i, j))));
  }
}

TEST_CASE("MappoViews picks observation indices 0-13 and 22-28", "[rl][mappo]") {
  RlMatrix obs(1, coopnav::kObsDim);
  for (int k = 0; k < coopnav::kObsDim; ++k) obs(0, k) = static_cast<float>(k);
  RlMatrix v;
  coopnav::MappoViews(obs, &v);
  REQUIRE(v.cols() == 21);
  for (int k = 0; k < 14; ++k) CHECK(v(0, k) == k);
  for (int k = 14; k < 21; ++k) CHECK(v(0, k) == k + 8);
}

TEST_CASE("MAPPO updates are deterministic and checkpoints round-trip", "[rl][mappo]") {
  for (const bool shared : {true, false}) {
    coopnav::MappoConfig cfg;
    cfg.hidden = 16;
    cfg.critic_hidden = 16;
    cfg.shared_actor = shared;
    cfg.epochs = 3;
    cfg.num_minibatches = 3;
    coopnav::MappoRolloutBuffer buffer(2);
    FillRandomRollout(2, 77, &buffer);
    REQUIRE(buffer.complete());
    auto run = [&](std::uint64_t seed) {
      coopnav::Rng rng(seed);
      auto learner = std::make_unique<coopnav::MappoLearner>(cfg, 2, rng);
      const coopnav::MappoUpdateStats s = learner->Update(buffer);
      CHECK(std::isfinite(s.value_loss));
      CHECK(std::isfinite(s.policy_loss));
      CHECK(s.steps == 24);
      return learner;
    };
    auto a = run(9), b = run(9), c = run(10);
    CHECK(a->Hash() == b->Hash());
    CHECK(a->Hash() != c->Hash());
    CHECK(a->num_actors() == (shared ? 1 : 2));
    // The update changed the parameters.
    coopnav::Rng rng(9);
    coopnav::MappoLearner fresh(cfg, 2, rng);
    CHECK(fresh.Hash() != a->Hash());
    // Save / Load: a learner built from another seed becomes bit-identical, and keeps updating alike.
    const std::string dir = TempDir(shared ? "ckpt_shared" : "ckpt_sep");
    std::filesystem::create_directories(dir);
    a->Save(dir + "/learner.safetensors");
    c->Load(dir + "/learner.safetensors");
    CHECK(c->Hash() == a->Hash());
    a->Update(buffer);
    c->Update(buffer);
    CHECK(c->Hash() == a->Hash());
    std::filesystem::remove_all(dir);
  }
  // An incomplete rollout is refused.
  coopnav::MappoConfig cfg;
  coopnav::Rng rng(1);
  coopnav::MappoLearner learner(cfg, 1, rng);
  coopnav::MappoRolloutBuffer buffer(1);
  RlMatrix o = RlMatrix::Zero(1, coopnav::kObsDim), u = RlMatrix::Zero(1, 3), lp = RlMatrix::Zero(1, 1);
  std::vector<char> active{1};
  coopnav::MappoStep s{&o, &o, &u, &lp, &active, 1.0f, false, false};
  buffer.Add(s);
  CHECK_THROWS_WITH(learner.Update(buffer), Contains("inside an episode"));
}

TEST_CASE("MAPPO value normalisation: GAE on de-normalised values, statistics in checkpoints", "[rl][mappo][value_norm]") {
  coopnav::MappoConfig cfg;
  cfg.hidden = 16;
  cfg.critic_hidden = 16;
  cfg.epochs = 1;
  cfg.num_minibatches = 1;
  cfg.value_norm = true;
  CHECK_FALSE(coopnav::MappoConfig{}.value_norm);  // off by default: earlier runs are unchanged
  CHECK(coopnav::ParseMappoConfig(R"({"value_norm": true})", "t.json").value_norm);
  CHECK_THROWS_WITH(coopnav::ParseMappoConfig(R"({"value_norm": 1})", "t.json"), Contains("t.json") && Contains("/value_norm"));
  coopnav::MappoRolloutBuffer buffer(2);
  FillRandomRollout(2, 77, &buffer);
  coopnav::Rng rng(9);
  coopnav::MappoLearner learner(cfg, 2, rng);
  // Before the first update the statistics are mean 0, variance 0.01: GAE sees 0.1 * V_critic.
  const int t_len = buffer.size();
  RlMatrix v, v_next;
  learner.Values(buffer.states().topRows(t_len), &v);
  learner.Values(buffer.next_states().topRows(t_len), &v_next);
  std::vector<float> r(t_len), vals(t_len), nexts(t_len), adv, ret;
  std::vector<char> term(buffer.terminated().begin(), buffer.terminated().begin() + t_len);
  std::vector<char> ends(buffer.ends().begin(), buffer.ends().begin() + t_len);
  for (int t = 0; t < t_len; ++t) {
    r[t] = cfg.reward_scale * buffer.rewards()[t];
    vals[t] = 0.1f * v(t, 0);
    nexts[t] = 0.1f * v_next(t, 0);
  }
  coopnav::ComputeGae(r, vals, nexts, term, ends, cfg.gamma, cfg.gae_lambda, &adv, &ret);
  double expected_mean = 0.0;
  for (float x : ret) expected_mean += x;
  expected_mean /= t_len;
  const coopnav::MappoUpdateStats s = learner.Update(buffer);
  // One minibatch, one epoch: one ValueNorm update, whose debiased mean is the batch mean.
  CHECK(learner.value_norm().mean() == Approx(expected_mean).epsilon(1e-6));
  CHECK(s.return_mean == Approx(expected_mean).epsilon(1e-5));
  CHECK(learner.value_norm().debiasing_term() > 0.0);
  // The statistics travel with the learner file and the restored learner keeps updating alike.
  const std::string dir = TempDir("value_norm_ckpt");
  std::filesystem::create_directories(dir);
  learner.Save(dir + "/learner.safetensors");
  coopnav::Rng other_rng(10);
  coopnav::MappoLearner restored(cfg, 2, other_rng);
  restored.Load(dir + "/learner.safetensors");
  CHECK(restored.value_norm().running_mean() == learner.value_norm().running_mean());
  CHECK(restored.value_norm().running_mean_sq() == learner.value_norm().running_mean_sq());
  CHECK(restored.value_norm().debiasing_term() == learner.value_norm().debiasing_term());
  CHECK(restored.Hash() == learner.Hash());
  learner.Update(buffer);
  restored.Update(buffer);
  CHECK(restored.Hash() == learner.Hash());
  CHECK(restored.value_norm().running_mean() == learner.value_norm().running_mean());
  // A file and a config that disagree about value_norm are refused, naming the file.
  coopnav::MappoConfig off = cfg;
  off.value_norm = false;
  coopnav::Rng off_rng(9);
  coopnav::MappoLearner plain(off, 2, off_rng);
  CHECK_THROWS_WITH(plain.Load(dir + "/learner.safetensors"),
                    Contains("learner.safetensors") && Contains("rl.value_norm off"));
  plain.Save(dir + "/plain.safetensors");
  CHECK_THROWS_WITH(restored.Load(dir + "/plain.safetensors"),
                    Contains("plain.safetensors") && Contains("missing tensor value_norm"));
  // With value_norm the same rollout trains a different critic than without.
  coopnav::Rng a_rng(9), b_rng(9);
  coopnav::MappoLearner with(cfg, 2, a_rng), without(off, 2, b_rng);
  with.Update(buffer);
  without.Update(buffer);
  RlMatrix v_with, v_without;
  with.Values(buffer.states().topRows(1), &v_with);
  without.Values(buffer.states().topRows(1), &v_without);
  CHECK(v_with(0, 0) != v_without(0, 0));
  std::filesystem::remove_all(dir);
}

namespace {

using coopnav::test::PointMass;

}  // namespace

TEST_CASE("MAPPO learns to reach a goal 5 m away better than random", "[rl][mappo][learning]") {
  const auto t0 = std::chrono::steady_clock::now();
  coopnav::MappoConfig cfg;
  cfg.hidden = 32;
  cfg.critic_hidden = 32;
  cfg.gamma = 0.9f;
  cfg.reward_scale = 1.0f;
  cfg.actor_lr = 3e-3f;
  cfg.critic_lr = 3e-3f;
  cfg.entropy_coef = 0.0f;
  cfg.epochs = 8;
  cfg.num_minibatches = 4;
  coopnav::Rng rng(123), env_rng(5);
  coopnav::MappoLearner learner(cfg, 1, rng);
  coopnav::MappoRolloutBuffer buffer(1);
  const std::vector<char> active{1};

  auto run_episode = [&](bool random, bool deterministic, bool store) {
    PointMass env;
    float ret = 0.0f;
    bool done = false, end = false;
    RlMatrix a(1, 3), u, lp;
    while (!end) {
      const RlMatrix o = env.Obs();
      if (random) {
        for (int j = 0; j < 3; ++j) a(0, j) = static_cast<float>(env_rng.Uniform(-1, 1));
      } else {
        learner.Act(o, deterministic, &a, &u, &lp);
      }
      const float r = env.Step(a, &done, &end);
      ret += r;
      if (store) {
        const RlMatrix next = env.Obs();
        buffer.Add({&o, &next, &u, &lp, &active, r, done, end});
      }
    }
    return ret;
  };

  float random_return = 0.0f;
  for (int e = 0; e < 20; ++e) random_return += run_episode(true, false, false) / 20.0f;
  const float untrained = run_episode(false, true, false);
  float trained = -1e9f;
  int updates = 0;
  for (; updates < 150 && trained < 4.5f; ++updates) {
    for (int e = 0; e < 8; ++e) run_episode(false, false, true);
    learner.Update(buffer);
    buffer.Clear();
    if (updates % 5 == 4) trained = run_episode(false, true, false);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  INFO("random " << random_return << " untrained " << untrained << " trained " << trained << " after " << updates << " updates, " << seconds << " s");
  std::cout << "[mappo learning] random " << random_return << " untrained " << untrained << " trained " << trained << " after " << updates
            << " updates, " << seconds << " s\n";
  CHECK(random_return < 1.0f);
  CHECK(trained > random_return + 3.0f);
  CHECK(trained > untrained + 3.0f);
  CHECK(updates < 150);  // the bound on the work; its time is printed, not asserted (a timed test fails on a busy machine)
}

namespace {
// A MAPPO trainer small enough for a test: maze_01, width 16, one PPO update per episode.
coopnav::MappoTrainConfig TinyMappoTrainConfig(int episodes, int epochs) {
  coopnav::MappoTrainConfig cfg;
  cfg.seed = 3;
  cfg.episodes = episodes;
  cfg.scenarios = {"maze_01"};
  cfg.rl.hidden = 16;
  cfg.rl.critic_hidden = 16;
  cfg.rl.rollout_episodes = 1;
  cfg.rl.epochs = epochs;
  return cfg;
}
}  // namespace

TEST_CASE("MappoTrainer runs a few episodes on maze_01 and writes a run directory", "[rl][mappo][smoke]") {
  coopnav::MappoTrainConfig cfg = TinyMappoTrainConfig(/*episodes=*/2, /*epochs=*/2);
  cfg.eval.interval = 2;
  cfg.eval.episodes = 1;
  cfg.train.final_eval = {"maze_01"};
  cfg.train.max_episode_steps = 30;  // training episodes only; maze_01's horizon is 500
  const std::string dir = TempDir("smoke");
  coopnav::MappoTrainer trainer(cfg, dir);
  int logged = 0;
  const coopnav::TrainRunSummary s = trainer.Run(0, nullptr, [&](const coopnav::TrainEpisodeLog& l) {
    ++logged;
    CHECK(l.steps > 0);
    CHECK(l.steps <= 30);
    CHECK(l.intervention_rate == 0.0);  // the intervention is off for MAPPO
  });
  CHECK(s.episodes == 2);
  CHECK(s.updates == 2);
  CHECK(logged == 2);
  CHECK(s.env_steps > 0);
  for (const char* f : {"config.json", "episodes.csv", "events.jsonl", "policy.safetensors"})
    CHECK(std::filesystem::exists(dir + "/" + f));
  std::istringstream csv(coopnav::ReadFile(dir + "/episodes.csv"));
  std::string line;
  int lines = 0;
  while (std::getline(csv, line)) ++lines;
  CHECK(lines == 3);
  const std::string events = coopnav::ReadFile(dir + "/events.jsonl");
  CHECK_THAT(events, Contains("\"event\":\"evaluation\"") && Contains("final_evaluation") && Contains("\"end\""));
  // The run directory loads back into a policy that RunRollouts flies.
  coopnav::MappoTrainConfig loaded_cfg;
  auto learner = coopnav::LoadMappoRun(dir, &loaded_cfg);
  CHECK(learner->Hash() == trainer.learner().Hash());
  CHECK(coopnav::MappoTrainConfigToJson(loaded_cfg) == coopnav::MappoTrainConfigToJson(trainer.config()));
  coopnav::MappoPolicy policy(learner.get(), /*deterministic=*/true);
  coopnav::NavEnv env(loaded_cfg.sim, loaded_cfg.task);
  const int maze = env.ScenarioIndex("maze_01");
  const coopnav::RolloutReport r = coopnav::RunRollouts(&env, maze, &policy, 1, 11);
  CHECK(r.summary.episodes == 1);
  std::filesystem::remove_all(dir);
}

TEST_CASE("MappoTrainer stops after train.max_nonfinite_updates refused updates in a row", "[rl][mappo][nonfinite]") {
  coopnav::MappoTrainConfig cfg = TinyMappoTrainConfig(/*episodes=*/10, /*epochs=*/1);
  cfg.eval.interval = 100;
  cfg.train.max_episode_steps = 10;
  cfg.train.max_nonfinite_updates = 3;
  const std::string dir = TempDir("nonfinite_stop");
  coopnav::MappoTrainer trainer(cfg, dir);
  trainer.learner().set_gradient_hook([](const std::string& step, const std::vector<coopnav::nn::NamedParameter>& params) {
    if (step == "critic") params[0].parameter->grad(0, 0) = NAN;
  });
  REQUIRE_THROWS_WITH(trainer.Run(), Contains("training stopped: 3 non-finite MAPPO updates in a row at update 3") &&
                                         Contains("train.max_nonfinite_updates") && Contains("critic gradient of"));
  CHECK(trainer.counters().episode == 3);  // one update per episode: the third refused update stops the run
  const std::string events = coopnav::ReadFile(dir + "/events.jsonl");
  CHECK_THAT(events, Contains("\"event\":\"nonfinite_update\""));
  // The key round-trips through the resolved config.
  CHECK(coopnav::ParseMappoTrainConfig(coopnav::MappoTrainConfigToJson(cfg), "resolved").train.max_nonfinite_updates == 3);
  std::filesystem::remove_all(dir);
}

// Not run by default: the measurement of docs/mappo.md. Environment:
//   COOPNAV_MAPPO_CONFIG (config file), COOPNAV_MAPPO_OUT (run directory),
//   COOPNAV_MAPPO_SECONDS (wall-clock training budget), COOPNAV_MAPPO_EVAL (comma-separated
//   scenarios, 20 episodes each, deterministic, seed 1), written to OUT/measure.json.
TEST_CASE("MAPPO measurement run", "[.][mappo-measure]") {
  const char* config_path = std::getenv("COOPNAV_MAPPO_CONFIG");
  const char* out = std::getenv("COOPNAV_MAPPO_OUT");
  REQUIRE(config_path != nullptr);
  REQUIRE(out != nullptr);
  const double budget = std::getenv("COOPNAV_MAPPO_SECONDS") ? std::atof(std::getenv("COOPNAV_MAPPO_SECONDS")) : 900.0;
  const std::string evals = std::getenv("COOPNAV_MAPPO_EVAL") ? std::getenv("COOPNAV_MAPPO_EVAL") : "maze_05,maze_mix";
  const coopnav::MappoTrainConfig cfg = coopnav::LoadMappoTrainConfig(config_path);
  coopnav::MappoTrainer trainer(cfg, out);
  std::atomic<bool> stop{false};
  const auto t0 = std::chrono::steady_clock::now();
  // The stop flag is checked between steps; the flag is set from the episode callback and from
  // a watchdog, so an episode in progress ends the run at the budget.
  std::thread watchdog([&] {
    while (!stop.load()) {
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > budget) stop.store(true);
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  });
  const coopnav::TrainRunSummary s = trainer.Run(0, &stop, [&](const coopnav::TrainEpisodeLog& l) {
    if (l.episode % 10 == 0)
      std::cerr << "episode " << l.episode << " " << l.scenario << " return " << l.team_return << " recent eta "
                << l.recent_eta << " xi " << l.recent_xi << " updates " << l.updates << " t " << l.seconds << "\n";
  });
  stop.store(true);
  watchdog.join();
  std::ostringstream json;
  json << "{\"episodes\": " << s.episodes << ", \"env_steps\": " << s.env_steps << ", \"updates\": " << s.updates
       << ", \"seconds\": " << s.seconds;
  std::stringstream names(evals);
  std::string name;
  while (std::getline(names, name, ',')) {
    const coopnav::MetricSummary m = trainer.Evaluate(name, 20, 1);
    json << ", \"" << name << "\": {\"eta\": " << m.eta << ", \"eta_ci\": [" << m.eta_ci.lo << ", " << m.eta_ci.hi
         << "], \"xi\": " << m.xi << ", \"xi_ci\": [" << m.xi_ci.lo << ", " << m.xi_ci.hi
         << "], \"terminal_distance\": " << m.terminal_distance << ", \"spl\": " << m.spl
         << ", \"episode_length\": " << m.episode_length << "}";
  }
  json << "}\n";
  coopnav::WriteFileAtomic(std::string(out) + "/measure.json", json.str());
  std::cout << json.str();
}
