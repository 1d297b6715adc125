// EpisodeSchedule, the order of an evaluation's episodes (RunRollouts and the Python environments).
#include <catch2/catch.hpp>

#include <cstdint>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/policy.hpp"
#include "coopnav/task/rollout.hpp"

using namespace coopnav;

TEST_CASE("EpisodeSchedule: seeds are the SplitMix64 stream, variants round-robin within each pool member", "[task][rollout]") {
  // Hand-rolled: the stream's outputs, and member e mod S on variant (e / S) mod V_member.
  const std::vector<int> counts = {3, 2};
  EpisodeSchedule schedule(11, counts);
  std::uint64_t stream = 11;
  for (int e = 0; e < 14; ++e) {
    INFO("episode " << e);
    CHECK(schedule.episode() == e);
    const EpisodeSchedule::Episode next = schedule.Next();
    CHECK(next.seed == SplitMix64(stream));
    CHECK(next.member == e % 2);
    CHECK(next.variant == (e / 2) % counts[static_cast<std::size_t>(e % 2)]);
  }
  CHECK(EpisodeSeeds(11, 3) == std::vector<std::uint64_t>{EpisodeSchedule(11, {1}).Next().seed,
                                                           EpisodeSeeds(11, 2)[1], EpisodeSeeds(11, 3)[2]});
  CHECK(EpisodeSeeds(5, 0).empty());
  CHECK_THROWS_AS(EpisodeSeeds(5, -1), Error);
  CHECK_THROWS_AS(EpisodeSchedule(0, {}), Error);
  CHECK_THROWS_AS(EpisodeSchedule(0, {2, 0}), Error);
}

TEST_CASE("EpisodeSchedule: Restart starts over, Seek moves the round robin and not the seeds", "[task][rollout]") {
  EpisodeSchedule schedule(3, {8});
  const std::vector<std::uint64_t> seeds = EpisodeSeeds(3, 4);
  CHECK(schedule.Next().seed == seeds[0]);
  schedule.Seek(5);
  const EpisodeSchedule::Episode second = schedule.Next();
  CHECK(second.seed == seeds[1]);
  CHECK(second.variant == 5);
  CHECK(schedule.Next().variant == 6);
  schedule.Seek(7);
  CHECK(schedule.Next().variant == 7);
  CHECK(schedule.Next().variant == 0);  // wraps around
  schedule.Restart(3);
  CHECK(schedule.episode() == 0);
  const EpisodeSchedule::Episode again = schedule.Next();
  CHECK(again.seed == seeds[0]);
  CHECK(again.variant == 0);
  CHECK_THROWS_AS(schedule.Seek(-1), Error);
}

TEST_CASE("RunRollouts flies the episodes of EpisodeSchedule in order", "[task][rollout]") {
  NavEnv env;
  const int a = env.ScenarioIndex("maze_01");
  const int b = env.ScenarioIndex("maze_05");
  auto greedy = MakeScriptedPolicy("greedy", env.GoalZScale(a));
  const std::vector<int> pool = {a, b};
  const RolloutReport r = RunRollouts(&env, pool, greedy.get(), 7, 9);
  EpisodeSchedule schedule(9, {static_cast<int>(env.model(a).variants().size()),
                               static_cast<int>(env.model(b).variants().size())});
  REQUIRE(r.records.size() == 7);
  for (const RolloutEpisode& episode : r.records) {
    const EpisodeSchedule::Episode next = schedule.Next();
    const WorldModel& model = env.model(pool[static_cast<std::size_t>(next.member)]);
    CHECK(episode.seed == next.seed);
    CHECK(episode.record.scenario == model.scenario().name);
    CHECK(episode.record.variant == model.variants()[static_cast<std::size_t>(next.variant)].id);
  }
}

TEST_CASE("EpisodeRecorder: who flew each agent-step, SCT's reference times, the outcome of each episode",
          "[task][rollout]") {
  TaskConfig task;
  task.safety.enabled = true;
  NavEnv env(SimConfig{}, task);
  const int maze = env.ScenarioIndex("maze_05");
  auto greedy = MakeScriptedPolicy("greedy", env.GoalZScale(maze));
  const RolloutReport r = RunRollouts(&env, maze, greedy.get(), 4, 3);
  const SimConfig& sim = env.sim_config();
  for (const RolloutEpisode& episode : r.records) {
    const EpisodeRecord& e = episode.record;
    int flown = 0, overridden = 0, safety = 0;
    for (int k : e.flown_steps) flown += k;
    for (int k : e.intervention_steps) overridden += k;
    for (int k : e.safety_steps) safety += k;
    CHECK(flown == e.steps * e.num_agents());
    CHECK(e.flown_steps[static_cast<int>(Flown::kOverride)] == overridden);
    CHECK(e.flown_steps[static_cast<int>(Flown::kFilter)] <= safety);  // corrected overrides count as the override's
    int at_goal = 0;  // the steps after each arrival
    for (int i = 0; i < e.num_agents(); ++i) {
      if (e.arrived[i]) at_goal += e.steps - e.arrival_step[i];
      CHECK(e.reference_steps[i] == Approx(e.shortest_path[i] / (sim.uav.v_max_xy * sim.dt)));
      CHECK(e.Sct(i) >= 0.0);
      CHECK(e.Sct(i) <= 1.0);
    }
    CHECK(e.flown_steps[static_cast<int>(Flown::kAtGoal)] == at_goal);
    CHECK((e.Outcome() == EpisodeOutcome::kArrived) == e.AllArrived());
  }
  const MetricSummary& s = r.summary;
  CHECK(s.flown_share[static_cast<int>(Flown::kOverride)] == Approx(s.intervention_rate));
  CHECK(s.outcome_rate[static_cast<int>(EpisodeOutcome::kArrived)] == s.eta);
  double total = 0.0;
  for (double x : s.flown_share) total += x;
  CHECK(total == Approx(1.0));
}

TEST_CASE("Greedy behind the safety filter without the override stalls in maze_04's pockets: a deadlock, no collision",
          "[task][rollout]") {
  TaskConfig task;
  task.safety.enabled = true;
  task.intervention.enabled = false;
  NavEnv env(SimConfig{}, task);
  const int maze = env.ScenarioIndex("maze_04");
  auto greedy = MakeScriptedPolicy("greedy", env.GoalZScale(maze));
  const RolloutReport r = RunRollouts(&env, maze, greedy.get(), 2, 1);
  for (const RolloutEpisode& episode : r.records) {
    CHECK(episode.record.Outcome() == EpisodeOutcome::kDeadlock);
    CHECK(episode.record.deadlock_step >= DeadlockConfig{}.window);
    CHECK(!episode.record.AnyCollision());
  }
  // A window longer than the horizon flags nothing: the same episodes time out.
  DeadlockConfig never;
  never.window = 1000;
  const RolloutReport t = RunRollouts(&env, std::vector<int>{maze}, greedy.get(), 2, 1, -1, nullptr, never);
  for (const RolloutEpisode& episode : t.records) CHECK(episode.record.Outcome() == EpisodeOutcome::kTimeout);
  CHECK(t.summary.eta == r.summary.eta);
}
