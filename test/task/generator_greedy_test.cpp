// The pockets of generated local_optima mazes trap the scripted greedy policy (issue 20): flown
// without the intervention it does not get the whole team to the goals, and with the
// intervention it mostly does (the traps are escapable, not walls across the arena).
#include <catch2/catch.hpp>

#include "coopnav/env/generator.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/policy.hpp"
#include "coopnav/task/rollout.hpp"

using namespace coopnav;

TEST_CASE("Greedy flight without intervention fails on generated local_optima mazes (200 seeds)",
          "[task][generator]") {
  TaskConfig task;
  task.intervention.enabled = false;
  NavEnv env(SimConfig{}, task);
  // One episode on each of seeds 0-199 (pair variants round-robin over the pool's members).
  const std::vector<int> pool = env.ScenarioPool("generated:local_optima:0-199");
  REQUIRE(pool.size() == 200);
  GreedyPolicy greedy(env.GoalZScale(pool.front()));
  const RolloutReport report = RunRollouts(&env, pool, &greedy, 200, 1);
  int failed = 0;
  for (const RolloutEpisode& e : report.records) failed += e.record.AllArrived() ? 0 : 1;
  INFO("greedy failed " << failed << " of 200 mazes");  // 200 of 200 when written
  CHECK(failed >= 190);
}

TEST_CASE("Greedy flight with the intervention escapes the pockets of generated local_optima mazes (200 seeds)",
          "[task][generator]") {
  NavEnv env;  // intervention on by default
  REQUIRE(env.task_config().intervention.enabled);
  const std::vector<int> pool = env.ScenarioPool("generated:local_optima:0-199");
  GreedyPolicy greedy(env.GoalZScale(pool.front()));
  const RolloutReport report = RunRollouts(&env, pool, &greedy, 200, 1);
  int arrived = 0;
  for (const RolloutEpisode& e : report.records) arrived += e.record.AllArrived() ? 1 : 0;
  INFO("greedy + intervention brought the team home in " << arrived << " of 200 mazes");  // 178 when written
  CHECK(arrived >= 150);  // most: the traps are escapable, not walls across the arena
}
