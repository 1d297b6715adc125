// coopnav-bench env: simulator throughput, single thread, random actions.
#include <sstream>

#include "bench/bench.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/env/lidar.hpp"
#include "coopnav/env/world.hpp"
#include "coopnav/task/safety_filter.hpp"
#include "coopnav/intervention/planned_escape.hpp"

namespace coopnav::bench {
namespace {

// How the safety filter takes part in a throughput run.
enum class Filter { kNone, kShadow, kApplied };

// Team steps per second of `model` under uniform random actions (episodes reset when done).
// kShadow runs the safety filter on a copy of the commands and steps the unfiltered ones, so the
// trajectories, and the simulator's share of the time, are exactly those of kNone: the ratio is
// the filter's own cost. kApplied steps the filtered commands.
double TeamStepsPerSecond(const WorldModel& model, int steps, int repeats, Filter filter = Filter::kNone) {
  WorldState state = model.MakeState();
  Rng rng(1);
  Eigen::MatrixX3d actions(model.num_agents(), 3), filtered(model.num_agents(), 3);
  SafetyConfig safety;
  safety.enabled = true;
  SafetyFilter shield(safety, model.config());
  std::vector<SafetyOutcome> outcomes;
  std::vector<double> rates;
  std::uint64_t episode = 0;
  model.Reset(episode, 0, &state);
  shield.Reset(state);
  for (int r = 0; r < repeats; ++r) {
    const double seconds = TimeSeconds([&] {
      for (int k = 0; k < steps; ++k) {
        if (state.done) {
          ++episode;
          model.Reset(episode, static_cast<int>(episode % model.variants().size()), &state);
          shield.Reset(state);
        }
        for (int i = 0; i < actions.rows(); ++i)
          for (int c = 0; c < 3; ++c) actions(i, c) = rng.Uniform(-1, 1);
        if (filter == Filter::kNone) {
          model.Step(actions, &state);
          continue;
        }
        filtered = actions;
        shield.Apply(model, state, &filtered, &outcomes);
        model.Step(filter == Filter::kApplied ? filtered : actions, &state);
      }
    });
    rates.push_back(steps / seconds);
  }
  return Median(rates);
}

// A 20 x 20 arena with `m` random 1 m boxes (kept off the two start/goal corridors).
Scenario ArenaWithBoxes(int m) {
  std::ostringstream j;
  j << R"({"name":"sweep","type":"basic","bounds":{"min":[0,0,0],"max":[20,20,3]},"obstacles":[)";
  Rng rng(77);
  for (int k = 0; k < m; ++k) {
    double x, y;
    do {
      x = rng.Uniform(1, 19);
      y = rng.Uniform(1, 19);
    } while (std::abs(y - 3) < 1.5 || std::abs(y - 17) < 1.5);
    j << (k ? "," : "") << R"({"box":{"center":[)" << x << "," << y << R"(,1.5],"size":[0.6,0.6,3]}})";
  }
  j << R"(],"pairs":[{"starts":[[2,3],[2,17]],"goals":[[18,3],[18,17]]}]})";
  return ParseScenario(j.str(), "sweep.json");
}

}  // namespace

nlohmann::json RunEnvBench(const BenchOptions& options) {
  const int steps = options.quick ? 2000 : 20000;
  const SimConfig config;
  const WorldModel model(LoadScenario("maze_05"), config);
  const double team_steps = TeamStepsPerSecond(model, steps, options.repeats);

  // Pure ray casting throughput (all 500 rays of one agent per call).
  const RayCaster& caster = model.ray_caster();
  WorldState state = model.MakeState();
  model.Reset(0, 0, &state);
  const DynamicScene scene{&state.position, config.uav.radius, &state.moving_center};
  std::vector<float> ranges(config.lidar.num_rays);
  Rng rng(3);
  std::vector<double> ray_rates;
  const int casts = options.quick ? 2000 : 20000;
  for (int r = 0; r < options.repeats; ++r) {
    const double seconds = TimeSeconds([&] {
      for (int k = 0; k < casts; ++k) {
        const Eigen::Vector3d p(rng.Uniform(1, 19), rng.Uniform(1, 19), 1.9);
        caster.CastRays(p, 0, scene, ranges.data());
      }
    });
    ray_rates.push_back(static_cast<double>(casts) * config.lidar.num_rays / seconds);
  }

  nlohmann::json scaling = nlohmann::json::array();
  for (int n : {2, 4, 8, 16, 32}) {
    const WorldModel m(LoadScenario("maze_05"), config, n);
    const int s = std::max(200, steps * 2 / n);
    const double rate = TeamStepsPerSecond(m, s, options.repeats);
    scaling.push_back({{"agents", n}, {"obstacles", m.scenario().boxes.size() + m.scenario().cylinders.size()},
                       {"team_steps_per_s", rate}, {"agent_steps_per_s", rate * n}});
  }
  for (int boxes : {0, 16, 64, 256}) {
    const WorldModel m(ArenaWithBoxes(boxes), config);
    const double rate = TeamStepsPerSecond(m, steps / 2, options.repeats);
    scaling.push_back({{"agents", 2}, {"obstacles", boxes}, {"team_steps_per_s", rate}, {"agent_steps_per_s", rate * 2}});
  }
  // The safety filter's cost (task/safety_filter): the same random flights with the filter in
  // shadow mode, and flights that execute its output, on a static and a dynamic maze.
  nlohmann::json safety = nlohmann::json::array();
  for (const char* name : {"maze_05", "maze_07"}) {
    const WorldModel m(LoadScenario(name), config);
    const double off = TeamStepsPerSecond(m, steps, options.repeats);
    const double shadow = TeamStepsPerSecond(m, steps, options.repeats, Filter::kShadow);
    const double applied = TeamStepsPerSecond(m, steps, options.repeats, Filter::kApplied);
    safety.push_back({{"scenario", name}, {"team_steps_per_s", off}, {"team_steps_per_s_shadow", shadow},
                      {"team_steps_per_s_applied", applied}, {"shadow_ratio", shadow / off}});
  }
  // The planned escape's map (intervention/sensed_map, the default planner's 0.25 m cell):
  // binning one scan's returns (every agent-step with the planner on) and one plan (every
  // `every` overridden steps), from random poses in maze_05 towards its first goal.
  const PlannerConfig plan;
  const Scenario& maze = model.scenario();
  SensedMap map(maze.bounds_min.head<2>(), maze.bounds_max.head<2>(), plan.cell);
  MapPlanner planner(map, plan);
  const int poses = 64;
  std::vector<Eigen::Vector2d> at(poses);
  std::vector<std::vector<float>> scans(poses, std::vector<float>(config.lidar.num_rays));
  for (int k = 0; k < poses; ++k) {
    at[k] = Eigen::Vector2d(rng.Uniform(1, 19), rng.Uniform(1, 19));
    caster.CastRays(Eigen::Vector3d(at[k].x(), at[k].y(), 1.9), 0, scene, scans[k].data());
  }
  const Eigen::Vector2d goal = model.variants()[0].goals[0].head<2>();
  std::vector<double> integrate_rates, plan_rates;
  const int integrates = options.quick ? 2000 : 20000, plans = options.quick ? 50 : 500;
  for (int r = 0; r < options.repeats; ++r) {
    map.Reset();
    planner.Reset();
    integrate_rates.push_back(integrates / TimeSeconds([&] {
      for (int k = 0; k < integrates; ++k)
        map.Integrate(at[k % poses], scans[k % poses].data(), config.lidar.num_rays, config.lidar.range);
    }));
    plan_rates.push_back(plans / TimeSeconds([&] {
      for (int k = 0; k < plans; ++k)
        planner.PlanBearing(&map, at[k % poses], goal, scans[k % poses].data(), config.lidar.num_rays, config.lidar.range,
                        /*replan=*/true);
    }));
  }
  const nlohmann::json sensed_map = {{"scenario", "maze_05"}, {"plan_cell", plan.cell},
                                     {"scans_integrated_per_s", Median(integrate_rates)},
                                     {"plans_per_s", Median(plan_rates)}};
  return {{"env",
           {{"scenario", "maze_05"},
            {"safety_filter", safety},
            {"sensed_map", sensed_map},
            {"agents", model.num_agents()},
            {"rays", config.lidar.num_rays},
            {"team_steps_per_s", team_steps},
            {"rays_per_s", Median(ray_rates)},
            {"scaling", scaling}}}};
}

}  // namespace coopnav::bench
