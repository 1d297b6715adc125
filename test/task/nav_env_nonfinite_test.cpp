// NavEnv turns a non-finite reward (or observation) into an error naming the scenario, step,
// agent and field, instead of handing it to the buffers and the learner.
#include <catch2/catch.hpp>

#include <cmath>

#include "coopnav/core/error.hpp"
#include "coopnav/task/nav_env.hpp"

using namespace coopnav;

TEST_CASE("NavEnv rejects a non-finite reward naming the agent and term", "[task][nav_env][nonfinite]") {
  TaskConfig task;
  task.reward.w_p = NAN;  // the distance term -w_p d_t becomes NaN at the first step
  NavEnv env(SimConfig{}, task);
  const int sc = env.ScenarioIndex("maze_01");
  env.Reset(1, sc, 0);  // rewards are zero at reset
  REQUIRE_THROWS_WITH(env.Step(Eigen::MatrixX3d::Zero(env.num_agents(), 3)),
                      Catch::Contains("NavEnv::Step: scenario maze_01, step 1: reward of agent 0, term distance, is not finite (") &&
                          Catch::Contains("nan)"));  // printed as nan or -nan
}

TEST_CASE("NavEnv rejects a non-finite action naming the agent and component", "[task][nav_env][nonfinite]") {
  NavEnv env;
  const int sc = env.ScenarioIndex("maze_01");
  env.Reset(1, sc, 0);
  Eigen::MatrixX3d a = Eigen::MatrixX3d::Zero(env.num_agents(), 3);
  a(1, 2) = INFINITY;
  REQUIRE_THROWS_WITH(env.Step(a), Catch::Contains("actions: agent 1 component 2 is not finite (inf)"));
  CHECK(env.state().step == 0);
}
