// API checks in the spirit of Gymnasium's check_env and PettingZoo's parallel_api_test.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/policy.hpp"
#include "coopnav/task/rollout.hpp"

using namespace coopnav;

namespace {

// Documented range of each observation entry (docs/task.md, obs/layout.hpp).
void CheckObservationRange(const ObsMatrix& obs) {
  for (int i = 0; i < obs.rows(); ++i) {
    for (int k = 0; k < kObsDim; ++k) {
      const float x = obs(i, k);
      INFO("agent " << i << " index " << k << " value " << x);
      REQUIRE(std::isfinite(x));
      const bool unit = (k >= kObsLidarBegin && k < kObsLidarBegin + kObsLidarSize) ||
                        (k >= kObsMemoryBegin && k < kObsDim);
      const float lo = unit ? 0.0f : -1.0f;
      REQUIRE(x >= lo - 1e-6f);
      REQUIRE(x <= 1.0f + 1e-6f);
    }
  }
}

}  // namespace

TEST_CASE("NavEnv: Step before Reset throws", "[task][nav_env]") {
  NavEnv env;
  CHECK_THROWS_AS(env.Step(Eigen::MatrixX3d::Zero(2, 3)), Error);
}

TEST_CASE("NavEnv: observations finite and in range, rewards finite, arrival sticky, on every built-in",
          "[task][nav_env]") {
  for (const std::string& name : BuiltinScenarioNames()) {
    DYNAMIC_SECTION(name) {
      NavEnv env;
      const int sc = env.ScenarioIndex(name);
      RandomPolicy random;
      GreedyPolicy greedy(env.model(sc).scenario().diagonal());
      Rng rng(7);
      for (int episode = 0; episode < 2; ++episode) {
        Policy* policy = episode == 0 ? static_cast<Policy*>(&random) : &greedy;
        const MultiAgentObs* obs = &env.Reset(100 + episode, sc, episode % env.model(sc).variants().size());
        const int n = env.num_agents();
        CheckObservationRange(obs->current);
        REQUIRE(obs->history.size() == static_cast<std::size_t>(n));
        REQUIRE(obs->history[0].rows() == 16);
        // Padding at reset: every row of the window is the first observation.
        CHECK((obs->history[0].row(0) - obs->current.row(0)).cwiseAbs().maxCoeff() == 0.0f);
        // Delta and previous action are 0 at reset.
        CHECK(obs->current.row(0).segment<kObsLidarDeltaSize>(kObsLidarDeltaBegin).cwiseAbs().maxCoeff() == 0.0f);
        CHECK(obs->current.row(0).segment<kObsPrevActionSize>(kObsPrevActionBegin).cwiseAbs().maxCoeff() == 0.0f);
        std::vector<char> arrived(n, 0);
        Eigen::MatrixX3d actions;
        int steps = 0;
        while (!env.done() && steps < 300) {
          policy->Act(*obs, rng, &actions);
          const StepResult& r = env.Step(actions);
          obs = &r.obs;
          ++steps;
          CheckObservationRange(r.obs.current);
          REQUIRE(std::isfinite(r.reward));
          REQUIRE(std::isfinite(r.team_reward));
          REQUIRE(r.reward == Approx(r.team_reward + r.agent_rewards.sum()));
          for (int i = 0; i < n; ++i) {
            REQUIRE(std::isfinite(r.agent_rewards[i]));
            REQUIRE(r.agent_rewards[i] == Approx(Sum(r.info.reward_terms[i])));
            if (arrived[i]) REQUIRE(r.info.arrived[i]);  // never un-arrives
            arrived[i] = r.info.arrived[i];
            REQUIRE(r.terminated[i] == r.info.arrived[i]);
            // The executed action is what the next observation reports as previous action.
            for (int c = 0; c < 3; ++c)
              REQUIRE(r.obs.current(i, kObsPrevActionBegin + c) == Approx(r.info.executed_actions(i, c)).margin(1e-6));
            REQUIRE(r.info.executed_actions.row(i).cwiseAbs().maxCoeff() <= 1.0);
          }
          REQUIRE(r.obs.history[0].row(15) == r.obs.current.row(0));
        }
      }
    }
  }
}

TEST_CASE("NavEnv: the same seed gives identical rollouts for 1000 steps, different seeds differ",
          "[task][nav_env]") {
  auto run = [](std::uint64_t seed) {
    NavEnv env;
    const int sc = env.ScenarioIndex("maze_07");  // moving obstacles: the seed matters
    RandomPolicy policy;
    Rng rng(seed);
    std::vector<double> trace;
    const MultiAgentObs* obs = &env.Reset(seed, sc, 0);
    Eigen::MatrixX3d actions;
    for (int t = 0; t < 1000; ++t) {
      if (env.done()) obs = &env.Reset(seed + t, sc, t % 4);
      policy.Act(*obs, rng, &actions);
      const StepResult& r = env.Step(actions);
      obs = &r.obs;
      trace.push_back(r.reward);
      for (int k = 0; k < kObsDim; ++k) trace.push_back(r.obs.current(0, k));
    }
    return trace;
  };
  const auto a = run(5), b = run(5), c = run(6);
  CHECK(a == b);
  CHECK(a != c);
}

TEST_CASE("NavEnv: bad actions are errors, out-of-range actions are clipped", "[task][nav_env]") {
  NavEnv env;
  env.Reset(1, "maze_01", 0);
  const int n = env.num_agents();
  Eigen::MatrixX3d a = Eigen::MatrixX3d::Zero(n, 3);
  a(0, 1) = std::nan("");
  CHECK_THROWS_AS(env.Step(a), Error);
  CHECK_THROWS_AS(env.Step(Eigen::MatrixX3d::Zero(n + 1, 3)), Error);
  a.setConstant(5.0);
  const StepResult& r = env.Step(a);
  CHECK(r.info.executed_actions.maxCoeff() <= 1.0);
}

TEST_CASE("NavEnv: the intervention overrides a stuck greedy agent and reports it", "[task][nav_env]") {
  TaskConfig on;
  NavEnv env(SimConfig{}, on);
  const int sc = env.ScenarioIndex("maze_04");
  GreedyPolicy greedy(env.model(sc).scenario().diagonal());
  Rng rng(1);
  const MultiAgentObs* obs = &env.Reset(1, sc, 0);
  Eigen::MatrixX3d actions;
  int overridden = 0, triggered = 0;
  while (!env.done()) {
    greedy.Act(*obs, rng, &actions);
    const StepResult& r = env.Step(actions);
    for (int i = 0; i < env.num_agents(); ++i) {
      triggered += r.info.local_optima_triggered[i];
      if (r.info.intervention_active[i]) {
        ++overridden;
        // The executed action is the override (0.8 of full speed), not the greedy action.
        CHECK(r.info.executed_actions.row(i).head<2>().norm() == Approx(0.8).margin(1e-9));
      }
    }
    obs = &r.obs;
  }
  CHECK(triggered > 0);
  CHECK(overridden > 0);
  CHECK(env.override_steps() == overridden);
}

TEST_CASE("NavEnv: an override ends only with the goal in line of sight (or at max_override)", "[task][nav_env]") {
  TaskConfig task;
  const InterventionConfig& ic = task.intervention;
  REQUIRE(ic.schedule.hold_until_goal_visible);
  NavEnv env(SimConfig{}, task);
  const int sc = env.ScenarioIndex("maze_06");
  GreedyPolicy greedy(env.model(sc).scenario().diagonal());
  Rng rng(1);
  const MultiAgentObs* obs = &env.Reset(1, sc, 0);
  const int n = env.num_agents();
  std::vector<char> was_active(n, 0);
  Eigen::MatrixX3d actions;
  int ends = 0, longest = 0;
  std::vector<int> run(n, 0);
  while (!env.done()) {
    greedy.Act(*obs, rng, &actions);
    const StepResult& r = env.Step(actions);
    obs = &r.obs;
    const WorldState& s = env.state();
    for (int i = 0; i < n; ++i) {
      run[i] = r.info.intervention_active[i] ? run[i] + 1 : 0;
      longest = std::max(longest, run[i]);
      const bool active = env.intervention(i).active;
      if (was_active[i] && !active && !s.arrived[i]) {
        ++ends;
        const Eigen::Vector3d to_goal = s.goal[i] - s.position[i];
        INFO("agent " << i << " step " << s.step);
        CHECK((InLineOfSight(s.lidar_ranges.row(i).data(), env.sim_config().lidar.num_rays,
                             env.sim_config().lidar.range, to_goal.head<2>(), ic.corridor, ic.schedule.sight_beyond_range) ||
               env.intervention(i).overridden_steps >= ic.schedule.max_override));
      }
      was_active[i] = active;
    }
  }
  CHECK(ends > 0);
  CHECK(longest > ic.schedule.duration);  // held past the first graded duration
  CHECK(longest <= ic.schedule.max_override);
  // The point of the hold: greedy + intervention gets both UAVs out of the maze_06 pockets.
  CHECK(env.state().AllArrived());
}

TEST_CASE("StepInfoFields reads every StepInfo member but local_optima, under its info name", "[task][nav_env]") {
  const std::vector<StepInfoField>& fields = StepInfoFields();
  std::vector<std::string> names;
  for (const StepInfoField& f : fields) names.emplace_back(f.name);
  CHECK(names == std::vector<std::string>{"reward_terms", "team_terms", "collisions", "arrived", "intervention",
                                          "local_optima_triggered", "dead_end", "executed_actions", "proposed_actions",
                                          "safety_corrected", "safety_feasible", "safety_correction"});
  // A stuck greedy team with the intervention and the safety filter on, so overrides and
  // corrections show; each field's values against the member, written out.
  TaskConfig task;
  task.safety.enabled = true;
  NavEnv env(SimConfig{}, task);
  const int sc = env.ScenarioIndex("maze_05");
  GreedyPolicy greedy(env.GoalZScale(sc));
  Rng rng(1);
  const MultiAgentObs* obs = &env.Reset(4, sc, 0);
  Eigen::MatrixX3d actions;
  const int n = env.num_agents();
  int checked = 0;
  for (int step = 0; step < 200 && !env.done(); ++step) {
    greedy.Act(*obs, rng, &actions);
    const StepResult& r = env.Step(actions);
    obs = &r.obs;
    const StepInfo& info = r.info;
    for (const StepInfoField& f : fields) {
      const std::string name = f.name;
      INFO("step " << step << " field " << name);
      const int entries = f.per_agent ? n : 1;
      for (int i = 0; i < entries; ++i)
        for (int k = 0; k < std::max(1, f.width); ++k) {
          double expected = 0.0;
          if (name == "reward_terms") expected = info.reward_terms[i][k];
          else if (name == "team_terms") expected = info.team_terms[k];
          else if (name == "collisions") expected = info.collisions[i][k];
          else if (name == "arrived") expected = info.arrived[i];
          else if (name == "intervention") expected = info.intervention_active[i];
          else if (name == "local_optima_triggered") expected = info.local_optima_triggered[i];
          else if (name == "dead_end") expected = info.dead_end[i];
          else if (name == "executed_actions") expected = info.executed_actions(i, k);
          else if (name == "proposed_actions") expected = info.proposed_actions(i, k);
          else if (name == "safety_corrected") expected = info.safety[i].corrected;
          else if (name == "safety_feasible") expected = info.safety[i].feasible;
          else if (name == "safety_correction") expected = info.safety[i].correction;
          REQUIRE(f.value(info, i, k) == expected);
          if (f.flag) REQUIRE((expected == 0.0 || expected == 1.0));
          ++checked;
        }
    }
  }
  CHECK(checked > 1000);
  CHECK(fields[0].width == kNumRewardTerms);
  CHECK_FALSE(fields[1].per_agent);
  CHECK(fields[1].width == kNumTeamRewardTerms);
  CHECK(fields[2].width == kNumCollisionTypes);
}

TEST_CASE("RunRollouts reports the S12 metrics and their JSON keys", "[task][nav_env]") {
  RolloutOptions options;
  options.scenario = "maze_01";
  options.episodes = 2;
  const RolloutReport r = RunRollouts(options);
  CHECK(r.summary.episodes == 2);
  CHECK(r.records.size() == 2);
  CHECK(r.summary.eta >= 0.0);
  CHECK(r.summary.eta <= 1.0);
  const std::string json = RolloutReportJson(r);
  for (const char* key : {"\"eta\"", "\"xi\"", "\"terminal_distance\"", "\"arrival_gap\"", "\"intervention_rate\"",
                          "\"episodes\"", "\"ci\"", "\"xi_by_type\"", "\"per_agent\"", "\"records\"", "\"sct\"",
                          "\"makespan\"", "\"flown_by\"", "\"outcomes\"", "\"deadlock_rate\"", "\"deadlock_step\""})
    CHECK(json.find(key) != std::string::npos);
}

TEST_CASE("RunRollouts flies the pair variants round-robin and repeats itself", "[task][nav_env]") {
  RolloutOptions options;
  options.scenario = "maze_05";
  options.episodes = 10;
  options.seed = 3;
  const RolloutReport a = RunRollouts(options);
  NavEnv env(options.sim, options.task);
  const auto& variants = env.model(env.ScenarioIndex("maze_05")).variants();
  REQUIRE(variants.size() == 8);
  REQUIRE(a.records.size() == 10);
  for (int e = 0; e < 10; ++e) CHECK(a.records[e].record.variant == variants[e % 8].id);
  // Same seed, same report; on a static maze without sensor noise the greedy policy does not
  // depend on the seed at all, so episodes of one variant are identical (notebook/notebook.md).
  CHECK(RolloutReportJson(RunRollouts(options)) == RolloutReportJson(a));
  options.seed = 4;
  const RolloutReport b = RunRollouts(options);
  CHECK(b.summary.eta == a.summary.eta);
  CHECK(b.summary.terminal_distance == a.summary.terminal_distance);
  CHECK(a.records[8].record.terminal_distance == a.records[0].record.terminal_distance);
  CHECK(a.records[9].record.steps == a.records[1].record.steps);
}

TEST_CASE("obs.lidar_log_r0 puts the log-encoded LiDAR sectors at indices 6-13", "[task][nav_env]") {
  TaskConfig task;
  task.obs.lidar_log_r0 = 0.5;
  task.intervention.enabled = false;
  SimConfig sim;
  NavEnv env(sim, task);
  const int sc = env.ScenarioIndex("maze_02");
  env.Reset(7, sc, 0);
  const MultiAgentObs& obs = env.Step(Eigen::MatrixX3d::Zero(env.num_agents(), 3)).obs;
  for (int i = 0; i < env.num_agents(); ++i) {
    const SectorReadings raw = env.state().lidar_sectors.row(i).transpose();
    REQUIRE(raw.minCoeff() < 0.5f);  // something within 6 m, so the encodings differ
    const SectorReadings expected = EncodeLidar(raw, sim.lidar.range / 0.5);
    for (int k = 0; k < kNumSectors; ++k) CHECK(obs.current(i, kObsLidarBegin + k) == Approx(expected[k]).margin(1e-6));
  }
}

TEST_CASE("reward.vertical_proximity counts the floor and ceiling in the proximity term's d_l", "[task][nav_env]") {
  for (bool vertical : {false, true}) {
    TaskConfig task;
    task.reward.vertical_proximity = vertical;
    task.intervention.enabled = false;
    SimConfig sim;
    NavEnv env(sim, task);
    const int sc = env.ScenarioIndex("maze_01");  // floor 0, ceiling 3 m
    env.Reset(7, sc, 0);
    Eigen::MatrixX3d descend = Eigen::MatrixX3d::Zero(env.num_agents(), 3);
    descend.col(2).setConstant(-1.0);
    // Take-off at 1.8 m; descend until agent 0 is below 0.8 m (inside tau_2) but above contact.
    const StepResult* r = nullptr;
    for (int t = 0; t < 100 && env.state().position[0].z() > 0.7; ++t) r = &env.Step(descend);
    REQUIRE(r != nullptr);
    const double z = env.state().position[0].z();
    REQUIRE(z < 0.8);
    REQUIRE(z > 0.3);
    const double lidar = env.state().lidar_sectors.row(0).minCoeff() * sim.lidar.range;
    REQUIRE(lidar > 1.5);  // no wall near: the LiDAR alone would give no penalty
    const double d_l = vertical ? std::min(lidar, z) : lidar;
    // Hand check at the hand-picked band: d_l = z in (0.3, 0.8) -> -(0.2 (1.5 - z) + 1.0 (0.8 - z)).
    const double expected = vertical ? -(0.2 * (1.5 - z) + 1.0 * (0.8 - z)) : 0.0;
    CHECK(ProximityPenalty(task.reward, d_l) == Approx(expected).margin(1e-9));
    CHECK(r->info.reward_terms[0][static_cast<int>(RewardTerm::kProximity)] == Approx(expected).margin(1e-9));
  }
}

TEST_CASE("goal_z_by_height divides observation index 2 by the volume's height, and greedy reads it back", "[task][nav_env]") {
  for (bool by_height : {false, true}) {
    TaskConfig task;
    task.obs.goal_z_by_height = by_height;
    task.intervention.enabled = false;
    NavEnv env(SimConfig{}, task);
    const int sc = env.ScenarioIndex("maze_02");  // bounds 20 x 20 x 3 m
    const Scenario& s = env.model(sc).scenario();
    const double scale = env.GoalZScale(sc);
    CHECK(scale == Approx(by_height ? 3.0 : s.diagonal()));
    env.Reset(7, sc, 0);
    Eigen::MatrixX3d climb = Eigen::MatrixX3d::Zero(env.num_agents(), 3);
    climb.col(2).setConstant(1.0);
    for (int t = 0; t < 3; ++t) env.Step(climb);  // leave the goal altitude
    const MultiAgentObs& obs = env.Step(climb).obs;
    for (int i = 0; i < env.num_agents(); ++i) {
      const double dz = env.state().goal[i].z() - env.state().position[i].z();
      REQUIRE(std::abs(dz) > 0.05);
      CHECK(obs.current(i, kObsGoalBegin + 2) * scale == Approx(dz).epsilon(1e-4));
    }
    GreedyPolicy greedy(scale);
    Rng rng(1);
    Eigen::MatrixX3d a;
    greedy.Act(obs, rng, &a);
    for (int i = 0; i < env.num_agents(); ++i) {
      const double dz = env.state().goal[i].z() - env.state().position[i].z();
      CHECK(a(i, 2) == Approx(std::clamp(dz, -1.0, 1.0)).epsilon(1e-4));  // same hold either way
    }
  }
}

TEST_CASE("RunRollouts over a pool spreads episodes over its members, a pool of one is the single-scenario call", "[task][rollout]") {
  NavEnv env;
  const int a = env.ScenarioIndex("maze_01");
  const int b = env.ScenarioIndex("maze_03");
  auto greedy = MakeScriptedPolicy("greedy", env.GoalZScale(a));
  const RolloutReport single = RunRollouts(&env, a, greedy.get(), 3, 5);
  const RolloutReport one = RunRollouts(&env, std::vector<int>{a}, greedy.get(), 3, 5);
  REQUIRE(one.records.size() == 3);
  for (std::size_t e = 0; e < 3; ++e) {
    CHECK(one.records[e].record.variant == single.records[e].record.variant);
    CHECK(one.records[e].record.steps == single.records[e].record.steps);
    CHECK(one.records[e].record.terminal_distance == single.records[e].record.terminal_distance);
  }
  const RolloutReport pool = RunRollouts(&env, std::vector<int>{a, b}, greedy.get(), 4, 5);
  REQUIRE(pool.records.size() == 4);
  CHECK(pool.records[0].record.scenario == "maze_01");
  CHECK(pool.records[1].record.scenario == "maze_03");
  CHECK(pool.records[2].record.scenario == "maze_01");
  CHECK(pool.records[0].record.variant == "p1/fwd");
  CHECK(pool.records[2].record.variant == "p1/rev");  // member 0's second variant
  CHECK(pool.records[3].record.variant == "p1/rev");
  CHECK(pool.records[1].record.shortest_path.front() > 0.0);
  CHECK(env.ScenarioPool("maze_03") == std::vector<int>{b});
}

TEST_CASE("NavEnv: the approach flies a visible goal's bearing until the policy's goal sector reads clear", "[task][nav_env]") {
  TaskConfig task;
  task.intervention.schedule.sight_beyond_range = true;
  task.intervention.schedule.approach = ApproachConfig{4.0};
  const InterventionConfig& ic = task.intervention;
  NavEnv env(SimConfig{}, task);
  const SimConfig& sim = env.sim_config();
  int approaching_steps = 0, releases = 0;
  for (const char* name : {"maze_06", "maze_mix"}) {
    const int sc = env.ScenarioIndex(name);
    GreedyPolicy greedy(env.model(sc).scenario().diagonal());
    Rng rng(1);
    const MultiAgentObs* obs = &env.Reset(1, sc, 0);
    const int n = env.num_agents();
    std::vector<char> approach(n, 0), was_active(n, 0);
    Eigen::MatrixX3d actions;
    while (!env.done()) {
      greedy.Act(*obs, rng, &actions);
      std::vector<Eigen::Vector3d> to_goal(n);
      for (int i = 0; i < n; ++i) to_goal[i] = env.state().goal[i] - env.state().position[i];
      const StepResult& r = env.Step(actions);
      obs = &r.obs;
      const WorldState& s = env.state();
      for (int i = 0; i < n; ++i) {
        INFO(name << " agent " << i << " step " << s.step);
        if (approach[i] && r.info.intervention_active[i]) {
          // The override's command is the goal's bearing at 0.8 of full speed.
          ++approaching_steps;
          const double bearing = std::atan2(to_goal[i].y(), to_goal[i].x());
          CHECK(r.info.proposed_actions(i, 0) == Approx(ic.action.speed * std::cos(bearing)).margin(1e-9));
          CHECK(r.info.proposed_actions(i, 1) == Approx(ic.action.speed * std::sin(bearing)).margin(1e-9));
        }
        const Eigen::Vector3d g = s.goal[i] - s.position[i];
        const bool in_sight = InLineOfSight(s.lidar_ranges.row(i).data(), sim.lidar.num_rays, sim.lidar.range, g.head<2>(),
                                            ic.corridor, ic.schedule.sight_beyond_range);
        const double reading = s.lidar_sectors(i, SectorOfDirection(g.x(), g.y())) * sim.lidar.range;
        const bool clear = reading >= std::min(ic.schedule.approach->clearance, g.head<2>().norm());
        const bool active = env.intervention(i).active;
        if (was_active[i] && !active && !s.arrived[i]) {
          // Released with the goal in sight and its sector clear (or held to max_override).
          ++releases;
          CHECK(((in_sight && clear) || env.intervention(i).overridden_steps >= ic.schedule.max_override));
        }
        approach[i] = active && !r.info.local_optima_triggered[i] && env.intervention(i).overridden_steps >= ic.schedule.min_override &&
                      in_sight && !clear;
        was_active[i] = active;
      }
    }
  }
  CHECK(approaching_steps > 0);
  CHECK(releases > 0);
}

TEST_CASE("obs.passage_half_width puts passage readings at indices 6-21, omega keeps the nearest returns", "[task][nav_env]") {
  TaskConfig plain, passage;
  plain.intervention.enabled = passage.intervention.enabled = false;
  passage.obs.passage_half_width = 0.35;
  SimConfig sim;
  NavEnv a(sim, plain), b(sim, passage);
  const int sa = a.ScenarioIndex("maze_mix"), sb = b.ScenarioIndex("maze_mix");
  a.Reset(3, sa, 0);
  b.Reset(3, sb, 0);
  const int n = a.num_agents();
  Eigen::MatrixX3d actions = Eigen::MatrixX3d::Zero(n, 3);
  actions.col(0).setConstant(0.7);
  std::vector<Eigen::Vector2d> points;
  std::vector<SectorReadings> previous(n);
  for (int i = 0; i < n; ++i)
    PassageSectors(b.state().lidar_ranges.row(i).data(), sim.lidar.num_rays, sim.lidar.range, 0.35, previous[i].data(), &points);
  int differing = 0;
  for (int t = 0; t < 40; ++t) {
    const ObsMatrix& oa = a.Step(actions).obs.current;
    const ObsMatrix& ob = b.Step(actions).obs.current;
    for (int i = 0; i < n; ++i) {
      INFO("step " << t << " agent " << i);
      // The observation does not change the flight: same state, same nearest-return entries elsewhere.
      REQUIRE(a.state().position[i] == b.state().position[i]);
      SectorReadings expected;
      PassageSectors(b.state().lidar_ranges.row(i).data(), sim.lidar.num_rays, sim.lidar.range, 0.35, expected.data(), &points);
      for (int k = 0; k < kNumSectors; ++k) {
        CHECK(ob(i, kObsLidarBegin + k) == Approx(expected[k]).margin(1e-6));
        CHECK(ob(i, kObsLidarDeltaBegin + k) == Approx(previous[i][k] - expected[k]).margin(1e-6));
        differing += std::abs(ob(i, kObsLidarBegin + k) - oa(i, kObsLidarBegin + k)) > 1e-3f;
      }
      for (int k = 0; k < kObsDim; ++k)
        if (k < kObsLidarBegin || k >= kObsLidarDeltaBegin + kObsLidarDeltaSize) CHECK(ob(i, k) == oa(i, k));
      previous[i] = expected;
    }
  }
  CHECK(differing > 0);
}

TEST_CASE("NavEnv: schedule.graded_release keeps an override that follows one without progress past min_override", "[task][nav_env]") {
  // A policy that flees its goal: every override turns it round, every release lets it flee
  // again, so no trigger follows progress and the escalation level climbs.
  auto runs_of = [](bool graded) {
    TaskConfig task;
    task.intervention.diagnosis.stall = true;
    task.intervention.schedule.sight_beyond_range = true;
    task.intervention.schedule.graded_release = graded;
    NavEnv env(SimConfig{}, task);
    env.Reset(3, env.ScenarioIndex("maze_01"), 0);
    std::vector<int> runs;
    int run = 0, level = 0;
    const InterventionConfig& ic = env.task_config().intervention;
    Eigen::MatrixX3d actions(env.num_agents(), 3);
    for (int t = 0; t < 400 && !env.done(); ++t) {
      for (int i = 0; i < env.num_agents(); ++i) {
        const Eigen::Vector2d away = (env.state().position[i] - env.state().goal[i]).head<2>().normalized();
        actions.row(i) << away.x(), away.y(), 0.0;
      }
      const StepResult& r = env.Step(actions);
      if (r.info.intervention_active[0]) {
        ++run;
        level = env.intervention(0).level;
      } else if (run > 0) {
        // With graded_release an override of level L lasts at least min_override + (L - 1) x
        // duration steps (the release waits; the graded duration itself is longer still).
        if (graded) CHECK(run >= ic.schedule.min_override + (level - 1) * ic.schedule.duration);
        runs.push_back(run);
        run = 0;
      }
    }
    return runs;
  };
  const InterventionConfig ic;
  const std::vector<int> off = runs_of(false), on = runs_of(true);
  REQUIRE(off.size() >= 3);
  REQUIRE(on.size() >= 2);
  // Without it the overrides end at the first visible-goal check (when written: 22 of 23 runs of
  // 5 steps, one of 12 held while the goal was hidden); with it the escalated ones last a graded
  // duration more per level (5 20 5 45 78 5 39 35).
  auto longer_than = [](const std::vector<int>& runs, int steps) {
    return std::count_if(runs.begin(), runs.end(), [&](int r) { return r > steps; });
  };
  CHECK(longer_than(off, ic.schedule.min_override + 1) <= 1);
  CHECK(longer_than(on, ic.schedule.min_override + ic.schedule.duration - 1) >= 3);
  CHECK(on.front() <= ic.schedule.min_override + 1);  // the first override (level 1) is not lengthened
}
