// Recurrent MAPPO (rl/mappo.hpp, `recurrent`; docs/mappo.md "Recurrent actor and critic"): the
// chunks of the minibatches, the K-windows rebuilt from a rollout against the environment's own
// histories (episode boundaries), each window a fresh LSTM pass from a zero state against a
// double-precision reference, the update reading the windows the team acted on, checkpoints, and
// a memory task that the MLP actor provably cannot solve and the recurrent one learns.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/env/scenario.hpp"
#include "coopnav/rl/mappo.hpp"
#include "coopnav/task/nav_env.hpp"

using coopnav::RlMatrix;
using Catch::Matchers::Contains;

namespace {

std::vector<char> Ends(int size, std::initializer_list<int> last_steps) {
  std::vector<char> ends(static_cast<std::size_t>(size), 0);
  for (int t : last_steps) ends[static_cast<std::size_t>(t)] = 1;
  return ends;
}

coopnav::MappoConfig SmallRecurrent(int window) {
  coopnav::MappoConfig cfg;
  cfg.recurrent = true;
  cfg.window = window;
  cfg.hidden = 8;
  cfg.critic_hidden = 8;
  return cfg;
}

// A NavEnv with K = `window`, episodes cut at `max_steps`, the intervention off.
coopnav::NavEnv ShortEnv(int window, int max_steps) {
  coopnav::TaskConfig task;
  task.obs.history = window;
  task.intervention.enabled = false;
  coopnav::SimConfig sim;
  sim.max_steps = max_steps;
  return coopnav::NavEnv(sim, task);
}

// torch.nn.LSTM (gates i, f, g, o) from a zero state over `steps` rows of `x`, in double.
std::vector<double> LstmReference(coopnav::nn::Lstm& lstm, const RlMatrix& x) {
  const Eigen::Index h = lstm.hidden();
  const auto& w_ih = lstm.weight_ih().value;
  const auto& w_hh = lstm.weight_hh().value;
  const auto& b_ih = lstm.bias_ih().value;
  const auto& b_hh = lstm.bias_hh().value;
  std::vector<double> hs(static_cast<std::size_t>(h), 0.0), cs(static_cast<std::size_t>(h), 0.0), z(static_cast<std::size_t>(4 * h));
  auto sigmoid = [](double v) { return 1.0 / (1.0 + std::exp(-v)); };
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    for (Eigen::Index g = 0; g < 4 * h; ++g) {
      double s = static_cast<double>(b_ih(0, g)) + b_hh(0, g);
      for (Eigen::Index j = 0; j < x.cols(); ++j) s += static_cast<double>(w_ih(g, j)) * x(t, j);
      for (Eigen::Index j = 0; j < h; ++j) s += static_cast<double>(w_hh(g, j)) * hs[static_cast<std::size_t>(j)];
      z[static_cast<std::size_t>(g)] = s;
    }
    for (Eigen::Index j = 0; j < h; ++j) {
      const auto k = static_cast<std::size_t>(j), hk = static_cast<std::size_t>(h);
      const double i = sigmoid(z[k]), f = sigmoid(z[hk + k]), g = std::tanh(z[2 * hk + k]), o = sigmoid(z[3 * hk + k]);
      cs[k] = f * cs[k] + i * g;
      hs[k] = o * std::tanh(cs[k]);
    }
  }
  return hs;
}

// Linear -> ReLU -> ... -> Linear in double.
std::vector<double> MlpReference(const coopnav::nn::Mlp& mlp, std::vector<double> x) {
  const auto& layers = mlp.layers();
  for (std::size_t l = 0; l < layers.size(); ++l) {
    const auto& w = layers[l].weight().value;
    const auto& b = layers[l].bias().value;
    std::vector<double> y(static_cast<std::size_t>(w.rows()));
    for (Eigen::Index o = 0; o < w.rows(); ++o) {
      double s = b(0, o);
      for (Eigen::Index j = 0; j < w.cols(); ++j) s += static_cast<double>(w(o, j)) * x[static_cast<std::size_t>(j)];
      y[static_cast<std::size_t>(o)] = l + 1 < layers.size() ? std::max(s, 0.0) : s;
    }
    x = std::move(y);
  }
  return x;
}

// A team observation of `agents` random K-windows (values in [-1, 1]), current = each last row.
coopnav::MultiAgentObs RandomWindows(int agents, int window, coopnav::Rng& data) {
  coopnav::MultiAgentObs obs;
  obs.current.resize(agents, coopnav::kObsDim);
  for (int i = 0; i < agents; ++i) {
    coopnav::ObsMatrix h(window, coopnav::kObsDim);
    for (int j = 0; j < h.size(); ++j) h.data()[j] = static_cast<float>(data.Uniform(-1, 1));
    obs.history.push_back(h);
    obs.current.row(i) = h.row(window - 1);
  }
  return obs;
}

}  // namespace

TEST_CASE("MappoChunks: runs of at most L steps that never cross an episode end", "[rl][mappo][recurrent]") {
  // Episodes of 7, 3 and 12 steps, L = 4 (hand-computed).
  const std::vector<char> ends = Ends(22, {6, 9, 21});
  const std::vector<std::pair<int, int>> expected{{0, 4}, {4, 3}, {7, 3}, {10, 4}, {14, 4}, {18, 4}};
  CHECK(coopnav::MappoChunks(ends, 22, 4) == expected);
  // L = 1: every step its own chunk; L larger than every episode: one chunk per episode.
  CHECK(coopnav::MappoChunks(ends, 22, 1).size() == 22);
  const std::vector<std::pair<int, int>> whole{{0, 7}, {7, 3}, {10, 12}};
  CHECK(coopnav::MappoChunks(ends, 22, 100) == whole);
  CHECK(coopnav::MappoChunks(ends, 0, 4).empty());
  CHECK_THROWS_WITH(coopnav::MappoChunks(ends, 21, 4), Contains("must end its episode"));
  CHECK_THROWS_WITH(coopnav::MappoChunks(ends, 22, 0), Contains("length"));
}

TEST_CASE("MappoWindowRows pads with the episode's first step and shifts the next window", "[rl][mappo][recurrent]") {
  // Two episodes of 3 steps, K = 3 (hand-computed; -1 = the step's next_obs).
  const std::vector<char> ends = Ends(6, {2, 5});
  const std::vector<int> current{0, 0, 0, 0, 0, 1, 0, 1, 2, 3, 3, 3, 3, 3, 4, 3, 4, 5};
  const std::vector<int> next{0, 0, -1, 0, 1, -1, 1, 2, -1, 3, 3, -1, 3, 4, -1, 4, 5, -1};
  CHECK(coopnav::MappoWindowRows(ends, 6, 3, false) == current);
  CHECK(coopnav::MappoWindowRows(ends, 6, 3, true) == next);
  // K = 1 is the current step alone.
  CHECK(coopnav::MappoWindowRows(ends, 6, 1, false) == std::vector<int>{0, 1, 2, 3, 4, 5});
  CHECK(coopnav::MappoWindowRows(ends, 6, 1, true) == std::vector<int>{-1, -1, -1, -1, -1, -1});
}

TEST_CASE("The windows rebuilt from a rollout are the environment's own histories", "[rl][mappo][recurrent]") {
  // Two episodes of a real NavEnv rollout (random actions, episodes cut at 30 steps); at every
  // step each agent's rebuilt window equals the history the environment returned.
  constexpr int kWindow = 5;
  coopnav::NavEnv env = ShortEnv(kWindow, /*max_steps=*/30);
  const int maze = env.AddScenario(coopnav::LoadScenario("maze_01"));
  const int n = env.model(maze).scenario().num_agents();
  std::vector<std::vector<coopnav::ObsMatrix>> histories, next_histories;  // [step][agent]
  std::vector<RlMatrix> currents, nexts;
  std::vector<char> ends;
  coopnav::Rng rng(4);
  Eigen::MatrixX3d actions(n, 3);
  for (int episode = 0; episode < 2; ++episode) {
    const coopnav::MultiAgentObs* obs = &env.Reset(10 + static_cast<std::uint64_t>(episode), maze, 0);
    while (!env.done()) {
      histories.push_back(obs->history);
      currents.emplace_back(obs->current);
      for (int i = 0; i < actions.size(); ++i) actions.data()[i] = rng.Uniform(-1, 1);
      const coopnav::StepResult& r = env.Step(actions);
      obs = &r.obs;
      next_histories.push_back(obs->history);
      nexts.emplace_back(obs->current);
      ends.push_back(r.done);
    }
  }
  const int size = static_cast<int>(ends.size());
  REQUIRE(size > 2 * kWindow);
  const std::vector<int> rows = coopnav::MappoWindowRows(ends, size, kWindow, false);
  const std::vector<int> next_rows = coopnav::MappoWindowRows(ends, size, kWindow, true);
  for (int t = 0; t < size; ++t) {
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < kWindow; ++k) {
        const auto e = static_cast<std::size_t>(t * kWindow + k);
        const RlMatrix want = histories[static_cast<std::size_t>(t)][static_cast<std::size_t>(i)].row(k);
        const RlMatrix want_next = next_histories[static_cast<std::size_t>(t)][static_cast<std::size_t>(i)].row(k);
        const RlMatrix got = currents[static_cast<std::size_t>(rows[e])].row(i);
        const RlMatrix got_next = next_rows[e] < 0 ? nexts[static_cast<std::size_t>(t)].row(i)
                                                   : currents[static_cast<std::size_t>(next_rows[e])].row(i);
        INFO("step " << t << " agent " << i << " slot " << k);
        CHECK(got == want);
        CHECK(got_next == want_next);
      }
    }
  }
}

TEST_CASE("Recurrent MAPPO acts from a fresh LSTM pass over each window (double-precision reference)",
          "[rl][mappo][recurrent]") {
  constexpr int kWindow = 4, kAgents = 2;
  const coopnav::MappoConfig cfg = SmallRecurrent(kWindow);
  coopnav::Rng rng(31), data(5);
  coopnav::MappoLearner learner(cfg, kAgents, rng);
  coopnav::MultiAgentObs obs = RandomWindows(kAgents, kWindow, data);
  RlMatrix actions, raw, log_prob;
  learner.Act(obs, /*deterministic=*/false, &actions, &raw, &log_prob);
  const float log_sigma = cfg.initial_log_std;
  for (int i = 0; i < kAgents; ++i) {
    RlMatrix views;
    coopnav::MappoViews(RlMatrix(obs.history[static_cast<std::size_t>(i)]), &views);
    const std::vector<double> mu = MlpReference(learner.actor(0), LstmReference(learner.actor_lstm(0), views));
    double lp = 0.0;
    for (int j = 0; j < 3; ++j) {
      const double z = (raw(i, j) - mu[static_cast<std::size_t>(j)]) / std::exp(static_cast<double>(log_sigma));
      lp += -0.5 * z * z - log_sigma - 0.5 * std::log(2.0 * M_PI);
      CHECK(actions(i, j) == Approx(std::tanh(raw(i, j))).margin(1e-6));
    }
    CHECK(log_prob(i, 0) == Approx(lp).margin(1e-4));
  }
  // Deterministic: tanh(mu) of the reference.
  learner.Act(obs, /*deterministic=*/true, &actions);
  for (int i = 0; i < kAgents; ++i) {
    RlMatrix views;
    coopnav::MappoViews(RlMatrix(obs.history[static_cast<std::size_t>(i)]), &views);
    const std::vector<double> mu = MlpReference(learner.actor(0), LstmReference(learner.actor_lstm(0), views));
    for (int j = 0; j < 3; ++j) CHECK(actions(i, j) == Approx(std::tanh(mu[static_cast<std::size_t>(j)])).margin(1e-5));
  }
  // The critic on windows of the global state, likewise.
  RlMatrix states(kWindow, kAgents * coopnav::kObsDim), values;
  for (int k = 0; k < kWindow; ++k)
    for (int i = 0; i < kAgents; ++i)
      states.block(k, i * coopnav::kObsDim, 1, coopnav::kObsDim) = obs.history[static_cast<std::size_t>(i)].row(k);
  learner.Values(states, &values);
  REQUIRE(values.rows() == 1);
  CHECK(values(0, 0) == Approx(MlpReference(learner.critic(), LstmReference(learner.critic_lstm(), states))[0]).margin(1e-5));
  // The MLP entry point and a short history are refused.
  CHECK_THROWS_WITH(learner.Act(obs.current, false, &actions), Contains("recurrent learner acts on the history"));
  obs.history[1] = obs.history[1].topRows(kWindow - 1).eval();
  CHECK_THROWS_WITH(learner.Act(obs, false, &actions), Contains("rl.window is 4"));
}

TEST_CASE("Recurrent MAPPO without a shared actor acts each agent with its own LSTM, step after step",
          "[rl][mappo][recurrent]") {
  constexpr int kWindow = 4, kAgents = 2;
  coopnav::MappoConfig cfg = SmallRecurrent(kWindow);
  cfg.shared_actor = false;
  coopnav::Rng rng(32), data(6);
  coopnav::MappoLearner learner(cfg, kAgents, rng);
  REQUIRE(learner.num_actors() == kAgents);
  RlMatrix actions;
  for (int step = 0; step < 3; ++step) {  // the actors' kept weight copies serve the later steps
    const coopnav::MultiAgentObs obs = RandomWindows(kAgents, kWindow, data);
    learner.Act(obs, /*deterministic=*/true, &actions);
    for (int i = 0; i < kAgents; ++i) {
      CAPTURE(step, i);
      RlMatrix views;
      coopnav::MappoViews(RlMatrix(obs.history[static_cast<std::size_t>(i)]), &views);
      const std::vector<double> mu = MlpReference(learner.actor(i), LstmReference(learner.actor_lstm(i), views));
      for (int j = 0; j < 3; ++j) CHECK(actions(i, j) == Approx(std::tanh(mu[static_cast<std::size_t>(j)])).margin(1e-5));
    }
  }
}

TEST_CASE("A recurrent update reads the windows the team acted on, checkpoints round-trip", "[rl][mappo][recurrent]") {
  // A real rollout acted by the recurrent learner; one epoch, one minibatch: the update's first
  // forward pass must give back the acting log-probabilities (approx_kl ~ 0, nothing clipped),
  // which holds only if every rebuilt window is the one the agent saw, boundaries included.
  constexpr int kWindow = 6;
  coopnav::NavEnv env = ShortEnv(kWindow, /*max_steps=*/25);
  const int maze = env.AddScenario(coopnav::LoadScenario("maze_02"));
  const int n = env.model(maze).scenario().num_agents();
  coopnav::MappoConfig cfg = SmallRecurrent(kWindow);
  cfg.epochs = 1;
  cfg.num_minibatches = 1;
  cfg.chunk_length = 7;
  cfg.value_norm = true;
  coopnav::Rng rng(8);
  coopnav::MappoLearner learner(cfg, n, rng);
  coopnav::MappoRolloutBuffer buffer(n);
  RlMatrix now, next, action, raw, log_prob;
  std::vector<char> active(static_cast<std::size_t>(n));
  for (int episode = 0; episode < 3; ++episode) {
    const coopnav::MultiAgentObs* obs = &env.Reset(20 + static_cast<std::uint64_t>(episode), maze, 0);
    while (!env.done()) {
      now = obs->current;
      for (int i = 0; i < n; ++i) active[static_cast<std::size_t>(i)] = !env.state().arrived[static_cast<std::size_t>(i)];
      learner.Act(*obs, false, &action, &raw, &log_prob);
      const coopnav::StepResult& r = env.Step(action.cast<double>());
      obs = &r.obs;
      next = r.obs.current;
      buffer.Add({&now, &next, &raw, &log_prob, &active, static_cast<float>(r.reward),
                  env.state().AllArrived() || (r.done && !env.state().truncated), r.done});
    }
  }
  const coopnav::MappoUpdateStats s = learner.Update(buffer);
  REQUIRE(s.nonfinite.empty());
  CHECK(s.steps == buffer.size());
  CHECK(std::abs(s.approx_kl) < 1e-5);
  CHECK(s.clip_fraction == 0.0f);
  // Save / Load and the MLP/recurrent mismatch.
  coopnav::Rng rng2(8);
  coopnav::MappoLearner twin(cfg, n, rng2);
  // The twin neither acted nor updated; a checkpoint makes it the learner, bit for bit.
  const std::string dir = (std::filesystem::temp_directory_path() / "coopnav_mappo_recurrent").string();
  std::filesystem::create_directories(dir);
  learner.Save(dir + "/a.safetensors");
  twin.Load(dir + "/a.safetensors");
  CHECK(twin.Hash() == learner.Hash());
  learner.Update(buffer);
  twin.Update(buffer);
  CHECK(twin.Hash() == learner.Hash());
  coopnav::MappoConfig mlp = cfg;
  mlp.recurrent = false;
  coopnav::Rng rng3(8);
  coopnav::MappoLearner plain(mlp, n, rng3);
  CHECK_THROWS_WITH(plain.Load(dir + "/a.safetensors"),
                    Contains(dir + "/a.safetensors") && Contains("holds a recurrent MAPPO learner but this config has rl.recurrent off"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("A memory task: the MLP actor cannot solve it, the recurrent one learns it", "[rl][mappo][recurrent][learning]") {
  // Episodes of 3 steps. Step 0 shows a cue c = +-1 in observation entry 0 (in MAPPO's view);
  // steps 1 and 2 show zeros. The only reward is a_x * c at step 2 (terminal). At step 2 the
  // current view is the same whatever the cue, so the mean greedy reward of an MLP actor over
  // both cues is exactly 0; the recurrent actor's window (K = 4) still holds the cue.
  constexpr int kWindow = 4, kSteps = 3;
  auto train = [&](bool recurrent) {
    coopnav::MappoConfig cfg = SmallRecurrent(kWindow);
    cfg.recurrent = recurrent;
    cfg.hidden = 16;
    cfg.critic_hidden = 16;
    cfg.reward_scale = 1.0f;
    cfg.actor_lr = 3e-3f;
    cfg.critic_lr = 3e-3f;
    cfg.entropy_coef = 0.0f;
    cfg.epochs = 4;
    cfg.num_minibatches = 2;
    cfg.chunk_length = 2;
    coopnav::Rng rng(17), cues(3);
    coopnav::MappoLearner learner(cfg, 1, rng);
    coopnav::MappoRolloutBuffer buffer(1);
    const std::vector<char> active{1};
    auto episode = [&](float cue, bool deterministic, bool store) {
      coopnav::MultiAgentObs obs;
      obs.current = coopnav::ObsMatrix::Zero(1, coopnav::kObsDim);
      obs.current(0, 0) = cue;
      obs.history.assign(1, coopnav::ObsMatrix(kWindow, coopnav::kObsDim));
      for (int k = 0; k < kWindow; ++k) obs.history[0].row(k) = obs.current.row(0);  // reset fill
      float reward = 0.0f;
      RlMatrix a, u, lp;
      for (int t = 0; t < kSteps; ++t) {
        const RlMatrix now = obs.current;
        learner.Act(obs, deterministic, &a, &u, &lp);
        reward = t == kSteps - 1 ? a(0, 0) * cue : 0.0f;
        coopnav::ObsMatrix after = coopnav::ObsMatrix::Zero(1, coopnav::kObsDim);
        for (int k = 0; k + 1 < kWindow; ++k) obs.history[0].row(k) = obs.history[0].row(k + 1);
        obs.history[0].row(kWindow - 1) = after.row(0);
        obs.current = after;
        const RlMatrix next = after;
        if (store) buffer.Add({&now, &next, &u, &lp, &active, reward, t == kSteps - 1, t == kSteps - 1});
      }
      return reward;
    };
    for (int update = 0; update < 60; ++update) {
      for (int e = 0; e < 16; ++e) episode(cues.Uniform(0, 1) < 0.5 ? -1.0f : 1.0f, false, true);
      learner.Update(buffer);
      buffer.Clear();
    }
    return 0.5f * (episode(1.0f, true, false) + episode(-1.0f, true, false));
  };
  const float mlp = train(false), recurrent = train(true);
  INFO("greedy mean reward: MLP " << mlp << ", recurrent " << recurrent);
  CHECK(std::abs(mlp) < 1e-6f);
  CHECK(recurrent > 0.8f);
}
