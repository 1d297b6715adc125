// The scripted policies: the names, and the planner follower (the strongest scripted bar).
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/env/world.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/policy.hpp"
#include "coopnav/task/rollout.hpp"

using namespace coopnav;

TEST_CASE("The scripted policies by name: random, greedy, follower", "[task][policy]") {
  CHECK(ScriptedPolicyNames() == std::vector<std::string>{"random", "greedy", "follower"});
  for (const std::string& name : ScriptedPolicyNames()) {
    CHECK(IsScriptedPolicy(name));
    CHECK(MakeScriptedPolicy(name, 1.0)->name() == name);
  }
  CHECK_FALSE(IsScriptedPolicy("builtin"));
  CHECK_THROWS_WITH(MakeScriptedPolicy("planner", 1.0), Catch::Contains("expected one of random, greedy, follower"));
}

TEST_CASE("The follower flies on the world's scans, on the planned escape's map: Act on an observation alone is refused",
          "[task][policy]") {
  // The environment keeps the planned escape's maps of the same planner config: after the reset
  // scan each UAV's map in the follower is the environment's, cell for cell.
  TaskConfig task;
  task.intervention.planner = FollowerPlanner();
  NavEnv env(SimConfig{}, task);
  const MultiAgentObs& obs = env.Reset(1, env.ScenarioIndex("maze_05"), 0);
  PlannerFollowerPolicy follower;
  follower.Reset(env.num_agents());
  Rng rng(1);
  Eigen::MatrixX3d actions;
  CHECK_THROWS_WITH(follower.Act(obs, rng, &actions), Catch::Contains("ActInWorld"));
  follower.ActInWorld(env.current_model(), env.state(), obs, rng, &actions);
  REQUIRE(actions.rows() == env.num_agents());
  for (int i = 0; i < env.num_agents(); ++i) {
    CHECK(actions.row(i).head<2>().norm() == Approx(1.0));  // full horizontal speed
    const SensedMap& map = follower.plans()->map(i);
    REQUIRE(env.sensed_map(i) != nullptr);
    CHECK(map.num_occupied() > 0);
    CHECK(map.occupied() == env.sensed_map(i)->occupied());
    CHECK_FALSE(follower.plans()->planner(i).path().empty());
  }
}

TEST_CASE("With its teammates mapped as walls the follower stalls head-on in maze_03: why it leaves them off", "[task][policy]") {
  // The shipped planner's fields as they are (planner.skip_teammates off): the two UAVs of pairs
  // p1 and p2 meet head-on, mirror-symmetrically, each plans round the other's returns, and the
  // filter holds them apart: a deadlock on 6 of the 8 variants, no collision.
  TaskConfig task;
  task.safety.enabled = true;
  task.intervention.enabled = false;
  NavEnv env(SimConfig{}, task);
  PlannerConfig mapped = FollowerPlanner();
  mapped.skip_teammates = false;
  PlannerFollowerPolicy follower(mapped);
  const RolloutReport r = RunRollouts(&env, env.ScenarioIndex("maze_03"), &follower, 8, 100);
  CHECK(r.summary.outcome_episodes[static_cast<int>(EpisodeOutcome::kDeadlock)] == 6);
  CHECK(r.summary.xi == 0.0);
}

TEST_CASE("Without noise the follower behind the safety filter reaches every goal of every built-in maze's variants",
          "[task][policy]") {
  // The follower alone (override off), the filter on, the default simulator (no noise): each pair
  // variant once; every agent must arrive within the horizon, without a collision.
  TaskConfig task;
  task.safety.enabled = true;
  task.intervention.enabled = false;
  NavEnv env(SimConfig{}, task);
  PlannerFollowerPolicy follower;
  for (const char* name : {"maze_01", "maze_02", "maze_03", "maze_04", "maze_05", "maze_06", "maze_07", "maze_mix"}) {
    const int maze = env.ScenarioIndex(name);
    const int variants = static_cast<int>(env.model(maze).variants().size());
    const RolloutReport r = RunRollouts(&env, maze, &follower, variants, 100);
    for (const RolloutEpisode& episode : r.records) {
      const EpisodeRecord& e = episode.record;
      INFO(name << " " << e.variant << " seed " << episode.seed << ": " << e.steps << " steps, outcome "
                << OutcomeName(e.Outcome()) << ", terminal distances " << e.terminal_distance[0] << ", "
                << e.terminal_distance[1]);
      CHECK(e.AllArrived());
      CHECK_FALSE(e.AnyCollision());
    }
  }
}
