#include "coopnav/task/rollout.hpp"

#include <cmath>
#include <limits>

#include "core/json.hpp"
#include "coopnav/core/error.hpp"
#include "coopnav/env/render.hpp"

namespace coopnav {

RolloutReport RunRollouts(NavEnv* env, int scenario, Policy* policy, int episodes, std::uint64_t seed,
                          int record_episode) {
  COOPNAV_THROW_UNLESS(episodes >= 1, "rollout: episodes must be >= 1, got " << episodes);
  const WorldModel& model = env->model(scenario);
  const int num_variants = static_cast<int>(model.variants().size());
  RolloutReport report;
  report.scenario = model.scenario().name;
  report.policy = policy->name();
  report.intervention = env->task_config().intervention.enabled;
  report.episodes = episodes;
  std::uint64_t seed_stream = seed;
  Eigen::MatrixX3d actions;
  int all_arrived = 0, collided = 0, gap_episodes = 0;
  double distance_sum = 0.0, gap_sum = 0.0;
  long long override_steps = 0, agent_steps = 0;
  for (int e = 0; e < episodes; ++e) {
    EpisodeRecord rec;
    rec.seed = SplitMix64(seed_stream);
    const int variant = e % num_variants;
    rec.variant = model.variants()[variant].id;
    Rng rng(rec.seed ^ 0x9e3779b97f4a7c15ull);  // the policy's own stream, apart from the world's
    const MultiAgentObs* obs = &env->Reset(rec.seed, scenario, variant);
    const int n = env->num_agents();
    policy->Reset(n);
    const bool record = e == record_episode;
    if (record) {
      rec.trajectories.assign(n, {});
      for (int i = 0; i < n; ++i) rec.trajectories[i].push_back(env->state().position[i]);
    }
    while (!env->done()) {
      policy->Act(*obs, rng, &actions);
      const StepResult& r = env->Step(actions);
      obs = &r.obs;
      rec.team_return += r.reward;
      if (record)
        for (int i = 0; i < n; ++i) rec.trajectories[i].push_back(env->state().position[i]);
    }
    const WorldState& s = env->state();
    rec.steps = s.step;
    rec.all_arrived = s.AllArrived();
    rec.agent_arrived = s.arrived;
    int first = std::numeric_limits<int>::max(), last = -1;
    for (int i = 0; i < n; ++i) {
      rec.terminal_distance += (s.goal[i] - s.position[i]).norm() / n;
      for (int c : s.collision_count[i]) rec.any_collision = rec.any_collision || c > 0;
      if (s.arrived[i]) {
        first = std::min(first, s.arrival_step[i]);
        last = std::max(last, s.arrival_step[i]);
      }
    }
    if (rec.all_arrived) rec.arrival_gap = last - first;
    rec.override_steps = env->override_steps();
    rec.active_agent_steps = env->active_agent_steps();
    all_arrived += rec.all_arrived ? 1 : 0;
    collided += rec.any_collision ? 1 : 0;
    distance_sum += rec.terminal_distance;
    if (rec.all_arrived) {
      gap_sum += rec.arrival_gap;
      ++gap_episodes;
    }
    override_steps += rec.override_steps;
    agent_steps += rec.active_agent_steps;
    report.records.push_back(std::move(rec));
  }
  report.eta = static_cast<double>(all_arrived) / episodes;
  report.xi = static_cast<double>(collided) / episodes;
  report.terminal_distance = distance_sum / episodes;
  report.arrival_gap = gap_episodes > 0 ? gap_sum / gap_episodes : std::numeric_limits<double>::quiet_NaN();
  report.intervention_rate = agent_steps > 0 ? static_cast<double>(override_steps) / agent_steps : 0.0;
  return report;
}

RolloutReport RunRollouts(const RolloutOptions& options) {
  TaskConfig task = options.task;
  task.intervention.enabled = options.intervention;
  NavEnv env(options.sim, task);
  const int scenario = env.ScenarioIndex(options.scenario);
  const auto policy = MakeScriptedPolicy(options.policy, env.model(scenario).scenario().diagonal());
  return RunRollouts(&env, scenario, policy.get(), options.episodes, options.seed, options.record_episode);
}

std::string RolloutReportJson(const RolloutReport& r) {
  using detail::Json;
  auto number_or_null = [](double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); };
  Json j = Json::object();
  j["scenario"] = r.scenario;
  j["policy"] = r.policy;
  j["intervention"] = r.intervention;
  j["episodes"] = r.episodes;
  j["eta"] = r.eta;
  j["xi"] = r.xi;
  j["terminal_distance"] = r.terminal_distance;
  j["arrival_gap"] = number_or_null(r.arrival_gap);
  j["intervention_rate"] = r.intervention_rate;
  Json records = Json::array();
  for (const auto& e : r.records) {
    Json x = Json::object();
    x["variant"] = e.variant;
    x["seed"] = e.seed;
    x["steps"] = e.steps;
    x["all_arrived"] = e.all_arrived;
    x["any_collision"] = e.any_collision;
    x["terminal_distance"] = e.terminal_distance;
    x["arrival_gap"] = e.arrival_gap >= 0 ? Json(e.arrival_gap) : Json(nullptr);
    x["override_steps"] = e.override_steps;
    x["team_return"] = e.team_return;
    Json arrived = Json::array();
    for (char a : e.agent_arrived) arrived.push_back(a != 0);
    x["agent_arrived"] = arrived;
    records.push_back(x);
  }
  j["records"] = records;
  return j.dump(2) + "\n";
}

std::string RolloutTrajectorySvg(const Scenario& scenario, const EpisodeRecord& record, const std::string& title) {
  SvgOptions options;
  options.title = title;
  options.trajectories = record.trajectories;
  options.astar_paths = false;
  for (std::size_t v = 0; v < scenario.Variants().size(); ++v)
    if (scenario.Variants()[v].id == record.variant) options.variant = static_cast<int>(v);
  return RenderScenarioSvg(scenario, options);
}

}  // namespace coopnav
