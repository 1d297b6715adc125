// Learning sanity: MASAC drives a 1-agent point mass to a goal 5 m away (a toy simulated here)
// to a clearly higher return than random actions, within a bounded number of updates.
#include <catch2/catch.hpp>
#include <cmath>

#include "support/point_mass.hpp"
#include "coopnav/rl/masac.hpp"

namespace {

using coopnav::test::PointMass;

}  // namespace

TEST_CASE("MASAC learns to reach a goal 5 m away better than random", "[rl][learning]") {
  coopnav::MasacConfig cfg;
  cfg.window = 1;
  cfg.hidden = 16;
  cfg.num_experts = 2;
  cfg.critic_hidden = 32;
  cfg.batch_size = 64;
  cfg.actor_lr = 3e-3f;
  cfg.critic_lr = 3e-3f;
  cfg.alpha_lr = 3e-3f;
  cfg.gamma = 0.9f;
  cfg.tau = 0.05f;
  cfg.initial_alpha = 0.1f;
  coopnav::Rng rng(123);
  coopnav::MasacLearner learner(cfg, 1, rng);
  coopnav::ReplayBuffer replay(5000, 1, cfg.window);
  coopnav::Rng env_rng(5), sample_rng(6);

  auto run_episode = [&](bool random, bool deterministic, bool store) {
    PointMass env;
    float ret = 0.0f;
    bool done = false, end = false;
    coopnav::RlMatrix a(1, 3);
    while (!end) {
      const coopnav::RlMatrix o = env.Obs();
      if (random) {
        for (int j = 0; j < 3; ++j) a(0, j) = static_cast<float>(env_rng.Uniform(-1, 1));
      } else {
        learner.Act({o}, deterministic, &a);
      }
      const bool start = env.t == 0;
      const float r = env.Step(a, &done, &end);
      ret += r;
      if (store) {
        const coopnav::RlMatrix next = env.Obs();
        coopnav::TeamStep s;
        s.obs = &o;
        s.next_obs = &next;
        s.action = &a;
        s.reward = r;
        s.done = done;
        s.episode_start = start;
        replay.Add(s);
      }
    }
    return ret;
  };

  float random_return = 0.0f;
  for (int e = 0; e < 20; ++e) random_return += run_episode(true, false, false) / 20.0f;

  coopnav::ReplayBatch batch;
  int updates = 0;
  for (int e = 0; e < 10; ++e) run_episode(true, false, true);  // warm-up
  float trained = -1e9f;
  for (int e = 0; e < 150 && trained < 4.5f; ++e) {
    run_episode(false, false, true);
    for (int u = 0; u < 20; ++u, ++updates) {
      replay.Sample(cfg.batch_size, sample_rng, &batch);
      learner.Update(batch);
    }
    if (e % 10 == 9) trained = run_episode(false, true, false);
  }
  INFO("random " << random_return << " trained " << trained << " after " << updates << " updates");
  CHECK(random_return < 1.0f);
  CHECK(trained > random_return + 3.0f);
  CHECK(updates <= 3000);
}
