// EpisodeSchedule, the order of an evaluation's episodes (RunRollouts and the Python environments).
#include <catch2/catch.hpp>

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/env/planning.hpp"
#include "coopnav/env/scenario.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/policy.hpp"
#include "coopnav/task/rollout.hpp"
#include "sanitized.hpp"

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

namespace {
std::string Num(double x) { return std::to_string(x); }

// A scenario at every documented limit (docs/scenario-format.md): a 1000 m arena, 64 agents x 256
// pairs crossing it (starts near x = 10..80 m, goals near x = 920..990 m), 4096 static obstacles
// in columns across the middle and 4096 moving boxes beside them.
std::string ArenaAtTheLimits() {
  std::string pairs, obstacles, moving;
  for (int p = 0; p < 256; ++p) {
    std::string starts, goals;
    for (int a = 0; a < 64; ++a) {
      const double y = 6 + 15.3 * a + 3.6 * (p / 64), x = 10 + 1.1 * (p % 64);
      starts += std::string(a ? "," : "") + "[" + Num(x) + "," + Num(y) + "]";
      goals += std::string(a ? "," : "") + "[" + Num(1000 - x) + "," + Num(y + 0.7) + "]";
    }
    pairs += std::string(p ? "," : "") + "{\"starts\":[" + starts + "],\"goals\":[" + goals + "]}";
  }
  for (int k = 0; k < 4096; ++k) {
    const double x = 200 + 9.0 * (k / 64), y = 8 + 15.3 * (k % 64) + 4.0;
    obstacles += std::string(k ? "," : "") +
                 (k % 2 ? "{\"cylinder\":{\"center\":[" + Num(x) + "," + Num(y) + "],\"radius\":1.0}}"
                        : "{\"box\":{\"center\":[" + Num(x) + "," + Num(y) + ",1.5],\"size\":[2.5,2.0,3],\"yaw\":0.4}}");
    moving += std::string(k ? "," : "") + "{\"size\":[1,1,3],\"from\":[" + Num(x + 4.5) + "," + Num(y - 3) +
              ",1.5],\"to\":[" + Num(x + 4.5) + "," + Num(y + 3) + ",1.5]}";
  }
  return R"({"name":"limits","type":"dynamic","bounds":{"min":[0,0,0],"max":[1000,1000,3]},"obstacles":[)" + obstacles +
         R"(],"moving_obstacles":[)" + moving + R"(],"pairs":[)" + pairs + "]}";
}
}  // namespace

TEST_CASE("ReferenceGridCell: 0.2 m up to 1e6 cells (every built-in and generated maze), coarser beyond", "[task][rollout]") {
  for (const char* name : {"maze_01", "maze_02", "maze_03", "maze_04", "maze_05", "maze_06", "maze_07", "maze_mix"})
    CHECK(ReferenceGridCell(LoadScenario(name)) == kReferenceCell);
  Scenario s = LoadScenario("maze_01");
  s.bounds_min = Eigen::Vector3d(-100, -100, 0);
  s.bounds_max = Eigen::Vector3d(100, 100, 3);  // the generator's largest arena: exactly 1e6 cells
  CHECK(ReferenceGridCell(s) == kReferenceCell);
  s.bounds_max.x() = 100.1;
  CHECK(ReferenceGridCell(s) > kReferenceCell);
  s.bounds_min = Eigen::Vector3d(0, 0, 0);
  s.bounds_max = Eigen::Vector3d(1000, 1000, 3);
  CHECK(ReferenceGridCell(s) == 1.0);
  s.bounds_max = Eigen::Vector3d(999.5, 433.3, 3);
  const double cell = ReferenceGridCell(s);
  const OccupancyGrid grid(s, 1.8, 0.3, cell);
  CHECK(static_cast<double>(grid.nx()) * grid.ny() <= kMaxReferenceCells);
  CHECK(static_cast<double>(grid.nx()) * grid.ny() > 0.99 * kMaxReferenceCells);  // no coarser than needed
}

TEST_CASE("ReferencePaths computes a variant's lengths once, when first asked, as ShortestPathLengths", "[task][rollout]") {
  NavEnv env;
  const WorldModel& model = env.model(env.ScenarioIndex("maze_04"));
  const std::vector<std::vector<double>> all = ShortestPathLengths(model, env.sim_config());
  ReferencePaths references(model, env.sim_config());
  const std::vector<double>& third = references.Lengths(3);
  CHECK(third == all[3]);
  CHECK(&references.Lengths(3) == &third);  // kept, not recomputed
  for (int v = 0; v < static_cast<int>(all.size()); ++v) CHECK(references.Lengths(v) == all[static_cast<std::size_t>(v)]);
  CHECK_THROWS_AS(references.Lengths(static_cast<int>(all.size())), Error);
}

TEST_CASE("The SPL references of a scenario at every limit take seconds for 20 episodes, not hours", "[task][rollout]") {
  // Before: A* on the 0.2 m grid (25e6 cells) for every agent of every one of the 1024 variants
  // before the first episode (coopnav-eval past 600 s for one episode). Now only the variants flown,
  // on a 1 m grid. The whole evaluation's bound (20 episodes <= 60 s): bench/eval_bound.sh.
  if (COOPNAV_SANITIZED) {
    WARN("skipped in a sanitized build: the searches are covered by the smaller tests");
    return;
  }
  const Scenario scenario = ParseScenario(ArenaAtTheLimits(), "limits.json");
  REQUIRE(scenario.num_agents() == 64);
  REQUIRE(scenario.pairs.size() == 256);
  CHECK(ReferenceGridCell(scenario) == 1.0);
  NavEnv env;
  const WorldModel& model = env.model(env.AddScenario(scenario));
  REQUIRE(model.variants().size() == 4 * 256);  // fwd, rev, swap, rev+swap per pair
  const auto t0 = std::chrono::steady_clock::now();
  ReferencePaths references(model, env.sim_config());
  EpisodeSchedule schedule(100, {static_cast<int>(model.variants().size())});
  for (int e = 0; e < 20; ++e) {
    const int variant = schedule.Next().variant;
    const PairVariant& pv = model.variants()[static_cast<std::size_t>(variant)];
    const std::vector<double>& lengths = references.Lengths(variant);
    REQUIRE(lengths.size() == 64);
    for (int i = 0; i < 64; ++i) {
      const double straight = (pv.goals[i] - pv.starts[i]).head<2>().norm();
      CHECK(lengths[i] >= straight - 1e-9);       // a path, no shorter than the straight line
      CHECK(lengths[i] <= 1.0824 * straight + 4);  // the octile bound (1 + (sqrt 2 - 1)^2 / 2...) plus detours
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  INFO("20 variants x 64 agents took " << seconds << " s");
  CHECK(seconds < 30);  // about 2.5 s in Release on the development machine, loaded
}
