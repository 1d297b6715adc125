// The pockets of generated local_optima mazes trap the scripted greedy policy (issue 20): flown
// without the intervention it does not get the whole team to the goals, and with the
// intervention it mostly does (the traps are escapable, not walls across the arena).
#include <catch2/catch.hpp>

#include "coopnav/env/generator.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/policy.hpp"
#include "coopnav/task/rollout.hpp"

using namespace coopnav;

TEST_CASE("Greedy flight without intervention fails on most variants of generated local_optima mazes",
          "[task][generator]") {
  TaskConfig task;
  task.intervention.enabled = false;
  NavEnv env(SimConfig{}, task);
  int episodes = 0, failed = 0;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    const int sc = env.AddScenario(GenerateScenario(ScenarioType::kLocalOptima, seed));
    GreedyPolicy greedy(env.GoalZScale(sc));
    const int variants = static_cast<int>(env.model(sc).variants().size());
    const RolloutReport report = RunRollouts(&env, sc, &greedy, variants, seed);
    int maze_failed = 0;
    for (const RolloutEpisode& e : report.records) maze_failed += e.record.AllArrived() ? 0 : 1;
    INFO("seed " << seed << ": greedy failed " << maze_failed << " of " << variants << " variants");
    CHECK(2 * maze_failed > variants);  // most variants of every maze
    episodes += variants;
    failed += maze_failed;
  }
  INFO("greedy failed " << failed << " of " << episodes << " episodes");
  CHECK(failed >= 0.9 * episodes);
}

TEST_CASE("Greedy flight with the intervention escapes the pockets of generated local_optima mazes", "[task][generator]") {
  NavEnv env;  // intervention on by default
  REQUIRE(env.task_config().intervention.enabled);
  int episodes = 0, arrived = 0;
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    const int sc = env.AddScenario(GenerateScenario(ScenarioType::kLocalOptima, seed));
    GreedyPolicy greedy(env.GoalZScale(sc));
    const RolloutReport report = RunRollouts(&env, sc, &greedy, 8, seed);
    for (const RolloutEpisode& e : report.records) arrived += e.record.AllArrived() ? 1 : 0;
    episodes += 8;
  }
  INFO("greedy + intervention brought the team home in " << arrived << " of " << episodes << " episodes");
  CHECK(arrived >= 0.7 * episodes);
}
