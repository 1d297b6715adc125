#include "coopnav/task/rollout.hpp"

#include <cmath>

#include "core/json.hpp"
#include "coopnav/core/error.hpp"
#include "coopnav/env/planning.hpp"
#include "coopnav/env/render.hpp"
#include "coopnav/task/replay.hpp"

namespace coopnav {
namespace {

// (N) metres from each agent to its goal, the deadlock monitor's input.
void GoalDistances(const WorldState& s, std::vector<double>* distance) {
  distance->resize(s.position.size());
  for (std::size_t i = 0; i < s.position.size(); ++i) (*distance)[i] = (s.goal[i] - s.position[i]).norm();
}

}  // namespace

RolloutReport RunRollouts(NavEnv* env, int scenario, Policy* policy, int episodes, std::uint64_t seed,
                          int record_episode, ReplayRecorder* replay) {
  return RunRollouts(env, std::vector<int>{scenario}, policy, episodes, seed, record_episode, replay);
}

RolloutReport RunRollouts(NavEnv* env, const std::vector<int>& scenarios, Policy* policy, int episodes,
                          std::uint64_t seed, int record_episode, ReplayRecorder* replay, const DeadlockConfig& deadlock) {
  COOPNAV_THROW_UNLESS(episodes >= 1, "rollout: episodes must be >= 1, got " << episodes);
  COOPNAV_THROW_UNLESS(!scenarios.empty(), "rollout: expected at least one scenario");
  const int num_scenarios = static_cast<int>(scenarios.size());
  RolloutReport report;
  report.scenario = env->model(scenarios.front()).scenario().name;
  if (num_scenarios > 1) report.scenario += " .. " + env->model(scenarios.back()).scenario().name;
  report.policy = policy->name();
  report.intervention = env->task_config().intervention.enabled;
  report.safety = env->task_config().safety.enabled;
  // A* lengths for SPL and SCT, once per (scenario, variant) flown.
  std::vector<ReferencePaths> references;
  std::vector<int> variant_counts;
  for (int s : scenarios) {
    variant_counts.push_back(static_cast<int>(env->model(s).variants().size()));
    references.emplace_back(env->model(s), env->sim_config());
  }
  EpisodeSchedule schedule(seed, std::move(variant_counts));
  EpisodeRecorder recorder(deadlock);
  for (int e = 0; e < episodes; ++e) {
    const EpisodeSchedule::Episode next = schedule.Next();
    const std::uint64_t episode_seed = next.seed;
    const int k = next.member, variant = next.variant;
    const int scenario = scenarios[static_cast<std::size_t>(k)];
    const std::vector<double>& lengths = references[static_cast<std::size_t>(k)].Lengths(variant);
    Rng rng(episode_seed ^ 0x9e3779b97f4a7c15ull);  // the policy's own stream, apart from the world's
    const MultiAgentObs& first = env->Reset(episode_seed, scenario, variant);
    RunEpisode(env, first, policy, rng, episode_seed, lengths, e == record_episode, &recorder, nullptr, replay);
    report.records.push_back(std::move(recorder.episode()));
  }
  SummarizeReport(&report);
  return report;
}

EpisodeSchedule::EpisodeSchedule(std::uint64_t seed, std::vector<int> variant_counts)
    : stream_(seed), variant_counts_(std::move(variant_counts)) {
  COOPNAV_THROW_UNLESS(!variant_counts_.empty(), "EpisodeSchedule: expected at least one scenario");
  for (std::size_t k = 0; k < variant_counts_.size(); ++k)
    COOPNAV_THROW_UNLESS(variant_counts_[k] >= 1,
                         "EpisodeSchedule: scenario " << k << " has " << variant_counts_[k] << " pair variants");
}

EpisodeSchedule::Episode EpisodeSchedule::Next() {
  const long members = static_cast<long>(variant_counts_.size());
  Episode out;
  out.seed = SplitMix64(stream_);
  // Members round-robin; within a member, its variants round-robin.
  out.member = static_cast<int>(episode_ % members);
  out.variant = static_cast<int>((episode_ / members) % variant_counts_[static_cast<std::size_t>(out.member)]);
  ++episode_;
  return out;
}

void EpisodeSchedule::Restart(std::uint64_t seed) {
  stream_ = seed;
  episode_ = 0;
}

void EpisodeSchedule::Seek(long episode) {
  COOPNAV_THROW_UNLESS(episode >= 0, "EpisodeSchedule::Seek: episode " << episode << " is negative");
  episode_ = episode;
}

std::vector<std::uint64_t> EpisodeSeeds(std::uint64_t seed, int count) {
  COOPNAV_THROW_UNLESS(count >= 0, "EpisodeSeeds: count must be >= 0, got " << count);
  std::vector<std::uint64_t> out;
  out.reserve(static_cast<std::size_t>(count));
  EpisodeSchedule schedule(seed, {1});
  for (int k = 0; k < count; ++k) out.push_back(schedule.Next().seed);
  return out;
}

std::string ReplayTitle(const RolloutReport& r, std::uint64_t seed) {
  return r.scenario + ", " + r.policy + (r.intervention ? " + intervention" : "") + (r.safety ? " + safety filter" : "") +
         ", seed " + std::to_string(seed);
}

bool RunEpisode(NavEnv* env, const MultiAgentObs& first, Policy* policy, Rng& rng, std::uint64_t seed,
                std::vector<double> shortest_path, bool trajectories, EpisodeRecorder* recorder,
                EpisodeObserver* observer, ReplayRecorder* replay, const std::atomic<bool>* stop) {
  const MultiAgentObs* obs = &first;
  policy->Reset(env->num_agents());
  if (replay) replay->BeginEpisode(*env, policy->name(), seed);
  recorder->Begin(*env, seed, std::move(shortest_path), trajectories);
  Eigen::MatrixX3d actions;
  while (!env->done()) {
    if (stop && stop->load()) return false;
    policy->ActInWorld(env->current_model(), env->state(), *obs, rng, &actions);
    recorder->Decide(policy->gate_weights());
    if (replay) replay->RecordDecision(*obs, policy->gate_weights());
    if (observer) observer->BeforeStep(*env, *obs);
    const StepResult& r = env->Step(actions);
    if (observer) observer->AfterStep(*env, r);
    if (replay) replay->RecordStep(*env, r);
    obs = &r.obs;
    recorder->Record(*env, r);
  }
  recorder->Finish(*env);
  return true;
}

ReferencePaths::ReferencePaths(const WorldModel& model, const SimConfig& sim)
    : model_(&model),
      z_(sim.uav.takeoff_z),
      inflate_(sim.uav.radius),
      lengths_(model.variants().size()),
      known_(model.variants().size(), 0) {}

ReferencePaths::~ReferencePaths() = default;
ReferencePaths::ReferencePaths(ReferencePaths&&) noexcept = default;
ReferencePaths& ReferencePaths::operator=(ReferencePaths&&) noexcept = default;

const std::vector<double>& ReferencePaths::Lengths(int variant) {
  COOPNAV_THROW_UNLESS(variant >= 0 && variant < static_cast<int>(lengths_.size()),
                       "ReferencePaths: variant " << variant << " of " << lengths_.size());
  const std::size_t v = static_cast<std::size_t>(variant);
  if (known_[v]) return lengths_[v];
  const Scenario& scenario = model_->scenario();
  if (!grid_) grid_ = std::make_unique<OccupancyGrid>(scenario, z_, inflate_, ReferenceGridCell(scenario));
  const PairVariant& pv = model_->variants()[v];
  for (std::size_t i = 0; i < pv.starts.size(); ++i) {
    const auto path = grid_->ShortestPath(pv.starts[i], pv.goals[i]);
    lengths_[v].push_back(path ? path->length : 0.0);
  }
  known_[v] = 1;
  return lengths_[v];
}

std::vector<std::vector<double>> ShortestPathLengths(const WorldModel& model, const SimConfig& sim) {
  ReferencePaths references(model, sim);
  std::vector<std::vector<double>> lengths;
  for (std::size_t v = 0; v < model.variants().size(); ++v) lengths.push_back(references.Lengths(static_cast<int>(v)));
  return lengths;
}

void EpisodeRecorder::Begin(const NavEnv& env, std::uint64_t seed, std::vector<double> shortest_path,
                            bool trajectories) {
  COOPNAV_THROW_UNLESS(env.started(), "EpisodeRecorder::Begin: the environment has not been reset");
  const int n = env.num_agents();
  episode_ = RolloutEpisode{};
  episode_.seed = seed;
  EpisodeRecord& rec = episode_.record;
  rec.scenario = env.current_model().scenario().name;
  rec.variant = env.current_model().variants()[static_cast<std::size_t>(env.state().variant)].id;
  rec.path_length.assign(n, 0.0);
  rec.intervention_steps.assign(n, 0);
  shortest_path_ = std::move(shortest_path);
  trajectories_ = trajectories;
  last_ = env.state().position;
  arrived_ = env.state().arrived;
  GoalDistances(env.state(), &distance_);
  monitor_.Reset(distance_);
  if (trajectories_) {
    episode_.trajectories.assign(n, {});
    for (int i = 0; i < n; ++i) episode_.trajectories[i].push_back(last_[i]);
  }
}

void EpisodeRecorder::Decide(const Eigen::MatrixXd* gate) {
  if (gate == nullptr) return;
  EpisodeRecord& rec = episode_.record;
  const Eigen::Index n = gate->rows();
  if (rec.gate_weight_sum.empty()) rec.gate_weight_sum.assign(n, std::vector<double>(gate->cols(), 0.0));
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index k = 0; k < gate->cols(); ++k) rec.gate_weight_sum[i][k] += (*gate)(i, k);
}

void EpisodeRecorder::Record(const NavEnv& env, const StepResult& r) {
  EpisodeRecord& rec = episode_.record;
  episode_.team_return += r.reward;
  RecordSafetyStep(r.info, &rec);
  for (int i = 0; i < env.num_agents(); ++i) {
    const Eigen::Vector3d& p = env.state().position[i];
    rec.path_length[i] += (p - last_[i]).norm();
    last_[i] = p;
    rec.intervention_steps[i] += r.info.intervention_active[i];
    if (r.info.intervention_active[i])
      for (char c : r.info.collisions[i]) rec.overridden_collisions += c;
    if (trajectories_) episode_.trajectories[i].push_back(p);
    const bool corrected = static_cast<std::size_t>(i) < r.info.safety.size() && r.info.safety[i].corrected;
    const Flown who = arrived_[i]                     ? Flown::kAtGoal
                      : r.info.intervention_active[i] ? Flown::kOverride
                      : corrected                     ? Flown::kFilter
                                                      : Flown::kPolicy;
    ++rec.flown_steps[static_cast<std::size_t>(who)];
  }
  // The first collision event's type (the first in CollisionType order within one step).
  for (int t = 0; t < kNumCollisionTypes && rec.first_collision_type < 0; ++t)
    for (int i = 0; i < env.num_agents(); ++i)
      if (r.info.collisions[i][static_cast<std::size_t>(t)]) rec.first_collision_type = t;
  arrived_ = env.state().arrived;
  GoalDistances(env.state(), &distance_);
  monitor_.Step(distance_, arrived_);
  rec.deadlock_step = monitor_.first_step();
}

void EpisodeRecorder::Finish(const NavEnv& env) {
  EpisodeRecord& rec = episode_.record;
  RecordEpisodeEnd(env.state(), &rec);
  const int n = env.num_agents();
  rec.shortest_path.assign(n, 0.0);
  for (int i = 0; i < n && i < static_cast<int>(shortest_path_.size()); ++i) rec.shortest_path[i] = shortest_path_[i];
  // T_ref of SCT: the reference path at full horizontal speed, in steps.
  const SimConfig& sim = env.sim_config();
  rec.reference_steps.assign(n, 0.0);
  for (int i = 0; i < n; ++i) rec.reference_steps[i] = rec.shortest_path[i] / (sim.uav.v_max_xy * sim.dt);
}

void SummarizeReport(RolloutReport* report) {
  std::vector<EpisodeRecord> records;
  records.reserve(report->records.size());
  for (const RolloutEpisode& ep : report->records) records.push_back(ep.record);
  report->summary = Summarize(records);
}

static_assert(kNumCollisionTypes == 3, "EpisodeRecord::collisions_by_type has one entry per CollisionType");

void RecordSafetyStep(const StepInfo& info, EpisodeRecord* rec) {
  const std::size_t n = info.safety.size();
  if (rec->safety_steps.size() != n) rec->safety_steps.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    rec->safety_steps[i] += info.safety[i].corrected ? 1 : 0;
    rec->safety_correction_sum += info.safety[i].correction;
  }
}

void RecordEpisodeEnd(const WorldState& s, EpisodeRecord* rec) {
  const int n = static_cast<int>(s.position.size());
  rec->steps = s.step;
  rec->arrived = s.arrived;
  rec->arrival_step = s.arrival_step;
  rec->terminal_distance.resize(n);
  rec->collisions.assign(n, 0);
  rec->collisions_by_type.fill(0);
  for (int i = 0; i < n; ++i) {
    rec->terminal_distance[i] = (s.goal[i] - s.position[i]).norm();
    for (int t = 0; t < kNumCollisionTypes; ++t) {
      rec->collisions[i] += s.collision_count[i][t];
      rec->collisions_by_type[static_cast<std::size_t>(t)] += s.collision_count[i][t];
    }
  }
}

RolloutReport RunRollouts(const RolloutOptions& options, ReplayRecorder* replay) {
  TaskConfig task = options.task;
  task.intervention.enabled = options.intervention;
  NavEnv env(options.sim, task);
  const std::vector<int> scenarios = env.ScenarioPool(options.scenario);
  const auto policy = MakeScriptedPolicy(options.policy, env.GoalZScale(scenarios.front()));
  RolloutReport report = RunRollouts(&env, scenarios, policy.get(), options.episodes, options.seed, options.record_episode,
                                     replay, options.deadlock);
  report.scenario = options.scenario;
  return report;
}

std::string RolloutReportJson(const RolloutReport& r) {
  using detail::Json;
  const MetricSummary& s = r.summary;
  auto interval = [](const Interval& i) { return Json::array({i.lo, i.hi}); };
  Json j = Json::object();
  j["scenario"] = r.scenario;
  j["policy"] = r.policy;
  j["intervention"] = r.intervention;
  j["episodes"] = s.episodes;
  j["eta"] = s.eta;
  j["xi"] = s.xi;
  j["terminal_distance"] = s.terminal_distance;
  j["arrival_gap"] = s.arrival_gap_episodes > 0 ? Json(s.arrival_gap) : Json(nullptr);
  j["spl"] = s.spl;
  j["intervention_rate"] = s.intervention_rate;
  j["safety"] = {{"enabled", r.safety}, {"rate", s.safety_rate}, {"correction", s.safety_correction}};
  j["episode_length"] = s.episode_length;
  j["xi_by_type"] = {{"static", s.xi_by_type[0]}, {"agent", s.xi_by_type[1]}, {"dynamic", s.xi_by_type[2]}};
  j["overridden_collision_share"] = s.overridden_collision_share;
  j["gate_weights"] = s.mean_gate_weights;
  j["per_agent"] = s.per_agent_success;
  j["ci"] = {{"eta", interval(s.eta_ci)},
             {"xi", interval(s.xi_ci)},
             {"terminal_distance", interval(s.terminal_distance_ci)},
             {"arrival_gap", interval(s.arrival_gap_ci)},
             {"spl", interval(s.spl_ci)},
             {"intervention_rate", interval(s.intervention_rate_ci)},
             {"episode_length", interval(s.episode_length_ci)}};
  Json per_agent_ci = Json::array();
  for (const Interval& i : s.per_agent_success_ci) per_agent_ci.push_back(interval(i));
  j["ci"]["per_agent"] = per_agent_ci;
  // Ours beyond S12 (docs/task.md, "Metrics"): keys added, none of the above changed.
  j["sct"] = s.sct;
  j["makespan"] = s.arrival_gap_episodes > 0 ? Json(s.makespan) : Json(nullptr);
  Json flown = Json::object(), flown_ci = Json::object();
  for (int k = 0; k < kNumFlown; ++k) {
    flown[FlownName(static_cast<Flown>(k))] = s.flown_share[k];
    flown_ci[FlownName(static_cast<Flown>(k))] = interval(s.flown_share_ci[k]);
  }
  j["flown_by"] = flown;
  Json outcomes = Json::object(), outcomes_ci = Json::object();
  for (int k = 0; k < kNumOutcomes; ++k) {
    outcomes[OutcomeName(static_cast<EpisodeOutcome>(k))] = s.outcome_rate[k];
    outcomes_ci[OutcomeName(static_cast<EpisodeOutcome>(k))] = interval(s.outcome_ci[k]);
  }
  j["outcomes"] = outcomes;
  j["deadlock_rate"] = s.deadlock_rate;
  j["ci"]["sct"] = interval(s.sct_ci);
  j["ci"]["makespan"] = interval(s.makespan_ci);
  j["ci"]["flown_by"] = flown_ci;
  j["ci"]["outcomes"] = outcomes_ci;
  j["ci"]["deadlock_rate"] = interval(s.deadlock_ci);
  Json records = Json::array();
  for (const auto& ep : r.records) {
    const EpisodeRecord& e = ep.record;
    Json x = Json::object();
    x["scenario"] = e.scenario;  // the member flown, for a pool
    x["variant"] = e.variant;
    x["seed"] = ep.seed;
    x["steps"] = e.steps;
    x["all_arrived"] = e.AllArrived();
    x["any_collision"] = e.AnyCollision();
    x["terminal_distance"] = e.terminal_distance;
    x["arrival_gap"] = e.AllArrived() ? Json(e.ArrivalGap()) : Json(nullptr);
    x["intervention_steps"] = e.intervention_steps;
    x["safety_steps"] = e.safety_steps;
    x["team_return"] = ep.team_return;
    Json arrived = Json::array();
    for (char a : e.arrived) arrived.push_back(a != 0);
    x["agent_arrived"] = arrived;
    x["outcome"] = OutcomeName(e.Outcome());
    x["makespan"] = e.AllArrived() ? Json(e.Makespan()) : Json(nullptr);
    x["deadlock_step"] = e.deadlock_step >= 0 ? Json(e.deadlock_step) : Json(nullptr);
    Json sct = Json::array();
    for (int i = 0; i < e.num_agents(); ++i) sct.push_back(e.Sct(i));
    x["sct"] = sct;
    Json flown_steps = Json::object();
    for (int k = 0; k < kNumFlown; ++k) flown_steps[FlownName(static_cast<Flown>(k))] = e.flown_steps[k];
    x["flown_by"] = flown_steps;
    records.push_back(x);
  }
  j["records"] = records;
  return j.dump(2) + "\n";
}

std::string RolloutTrajectorySvg(const Scenario& scenario, const RolloutEpisode& episode, const std::string& title) {
  const EpisodeRecord& record = episode.record;
  SvgOptions options;
  options.title = title;
  options.trajectories = episode.trajectories;
  options.astar_paths = false;
  options.height_profile = true;
  for (std::size_t v = 0; v < scenario.Variants().size(); ++v)
    if (scenario.Variants()[v].id == record.variant) options.variant = static_cast<int>(v);
  return RenderScenarioSvg(scenario, options);
}

}  // namespace coopnav
