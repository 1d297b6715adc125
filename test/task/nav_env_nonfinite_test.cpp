// NavEnv turns a non-finite reward (or observation) into an error naming the scenario, step,
// agent and field, instead of handing it to the buffers and the learner.
#include <catch2/catch.hpp>

#include <cmath>

#include "coopnav/core/error.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/policy.hpp"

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

TEST_CASE("A step rejected for a non-finite action leaves the environment as it was", "[task][nav_env][nonfinite]") {
  // Two environments fly the same greedy steps on maze_04 until agent 0's override runs; one of
  // them is then handed a step whose last agent's action is NaN. Its next step must equal the
  // other's: the rejected step advanced no agent's override, monitor or memory.
  NavEnv a, b;
  const int sc = a.ScenarioIndex("maze_04");
  b.ScenarioIndex("maze_04");
  GreedyPolicy greedy(a.model(sc).scenario().diagonal());
  Rng rng(1);
  const MultiAgentObs* obs = &a.Reset(1, sc, 0);
  b.Reset(1, sc, 0);
  Eigen::MatrixX3d actions;
  bool overriding = false;
  while (!a.done() && !overriding) {
    greedy.Act(*obs, rng, &actions);
    const StepResult& r = a.Step(actions);
    b.Step(actions);
    overriding = r.info.intervention_active[0] != 0;
    obs = &r.obs;
  }
  REQUIRE(overriding);
  greedy.Act(*obs, rng, &actions);
  Eigen::MatrixX3d bad = actions;
  bad(a.num_agents() - 1, 0) = NAN;
  REQUIRE_THROWS_WITH(b.Step(bad), Catch::Contains("is not finite"));
  const StepResult ra = a.Step(actions);
  const StepResult& rb = b.Step(actions);
  CHECK(ra.obs.current == rb.obs.current);
  CHECK(ra.reward == rb.reward);
  CHECK(ra.info.intervention_active == rb.info.intervention_active);
  CHECK(ra.info.executed_actions == rb.info.executed_actions);
  CHECK(a.override_steps() == b.override_steps());
  CHECK(a.state().step == b.state().step);
}
