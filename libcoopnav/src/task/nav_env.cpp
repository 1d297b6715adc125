#include "coopnav/task/nav_env.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "coopnav/core/error.hpp"
#include "coopnav/obs/scan_geometry.hpp"

namespace coopnav {

const std::vector<StepInfoField>& StepInfoFields() {
  static_assert(std::tuple_size<RewardBreakdown>::value == kNumRewardTerms, "reward_terms: one value per RewardTerm");
  // clang-format off
  static const std::vector<StepInfoField> fields = {
      {"reward_terms", true, kNumRewardTerms, false,
       [](const StepInfo& s, int i, int k) { return s.reward_terms[i][k]; }},
      {"team_terms", false, kNumTeamRewardTerms, false,
       [](const StepInfo& s, int, int k) { return s.team_terms[k]; }},
      {"collisions", true, kNumCollisionTypes, true,
       [](const StepInfo& s, int i, int k) { return static_cast<double>(s.collisions[i][k]); }},
      {"arrived", true, 0, true, [](const StepInfo& s, int i, int) { return static_cast<double>(s.arrived[i]); }},
      {"intervention", true, 0, true,
       [](const StepInfo& s, int i, int) { return static_cast<double>(s.intervention_active[i]); }},
      {"local_optima_triggered", true, 0, true,
       [](const StepInfo& s, int i, int) { return static_cast<double>(s.local_optima_triggered[i]); }},
      {"dead_end", true, 0, true, [](const StepInfo& s, int i, int) { return static_cast<double>(s.dead_end[i]); }},
      {"executed_actions", true, 3, false, [](const StepInfo& s, int i, int k) { return s.executed_actions(i, k); }},
      {"proposed_actions", true, 3, false, [](const StepInfo& s, int i, int k) { return s.proposed_actions(i, k); }},
      {"safety_corrected", true, 0, true,
       [](const StepInfo& s, int i, int) { return s.safety[i].corrected ? 1.0 : 0.0; }},
      {"safety_feasible", true, 0, true,
       [](const StepInfo& s, int i, int) { return s.safety[i].feasible ? 1.0 : 0.0; }},
      {"safety_correction", true, 0, false, [](const StepInfo& s, int i, int) { return s.safety[i].correction; }},
  };
  // clang-format on
  return fields;
}

namespace {

// A NaN/Inf observation or reward is an error naming the scenario, step, agent and field: it
// would otherwise reach the replay buffer and the learner.
void CheckFiniteResult(const StepResult& r, const ObsLayout& layout, const std::string& scenario, int step,
                       const char* where) {
  const ObsMatrix& o = r.obs.current;
  if (!o.allFinite()) {
    for (Eigen::Index i = 0; i < o.rows(); ++i)
      for (Eigen::Index k = 0; k < o.cols(); ++k)
        COOPNAV_THROW_UNLESS(std::isfinite(o(i, k)), where << ": scenario " << scenario << ", step " << step
                                                           << ": observation of agent " << i << ", index " << k << " ("
                                                           << layout.FieldName(static_cast<int>(k)) << "), is not finite ("
                                                           << o(i, k) << ")");
  }
  for (std::size_t i = 0; i < r.info.reward_terms.size(); ++i) {
    for (int t = 0; t < kNumRewardTerms; ++t) {
      const double v = r.info.reward_terms[i][static_cast<std::size_t>(t)];
      COOPNAV_THROW_UNLESS(std::isfinite(v), where << ": scenario " << scenario << ", step " << step << ": reward of agent "
                                                   << i << ", term " << ToString(static_cast<RewardTerm>(t))
                                                   << ", is not finite (" << v << ")");
    }
  }
  for (int t = 0; t < kNumTeamRewardTerms; ++t) {
    const double v = r.info.team_terms[static_cast<std::size_t>(t)];
    COOPNAV_THROW_UNLESS(std::isfinite(v), where << ": scenario " << scenario << ", step " << step << ": team reward term "
                                                 << ToString(static_cast<TeamRewardTerm>(t)) << " is not finite (" << v
                                                 << ")");
  }
  // The sums of finite terms can still overflow.
  COOPNAV_THROW_UNLESS(std::isfinite(r.reward) && std::isfinite(r.team_reward) && r.agent_rewards.allFinite(),
                       where << ": scenario " << scenario << ", step " << step << ": the summed reward is not finite ("
                             << r.reward << ")");
}

}  // namespace

NavEnv::NavEnv(const SimConfig& sim, const TaskConfig& task)
    : sim_(sim), task_(task), layout_(ObservationLayout(task.obs)), intervention_(task.intervention, task.obs.memory.window, sim) {
  COOPNAV_THROW_UNLESS(sim.lidar.num_sectors == kNumSectors,
                       "NavEnv: the observation needs " << kNumSectors << " LiDAR sectors, got "
                                                        << sim.lidar.num_sectors);
  if (task.safety.enabled) safety_ = std::make_unique<SafetyFilter>(task.safety, sim);
  if (task.obs.guide) {
    GuideConfig guide;
    guide.planner.cell = task.obs.guide->cell;
    guide.planner.lookahead = task.obs.guide->lookahead;
    guide.planner.every = task.obs.guide->every;
    guide_ = std::make_unique<PathGuide>(guide, sim);
  }
  if (task.obs.scan) CheckFineLidarSectors(task.obs.scan->sectors, sim.lidar.num_rays);
  const auto begin = [this](const char* name) {
    const ObsBlock* b = layout_.Find(name);
    return b ? b->begin : -1;
  };
  guided_ = {begin("guide"), begin("scan"), begin("teammates")};
}

const Eigen::MatrixX3d& NavEnv::buffer_actions() const {
  const bool proposed = safety_ && task_.safety.replay_action == ReplayAction::kProposed;
  return proposed ? result_.info.proposed_actions : result_.info.executed_actions;
}
NavEnv::~NavEnv() = default;
NavEnv::NavEnv(NavEnv&&) noexcept = default;
NavEnv& NavEnv::operator=(NavEnv&&) noexcept = default;

int NavEnv::AddScenario(Scenario scenario) {
  models_.push_back(std::make_unique<WorldModel>(std::move(scenario), sim_));
  return static_cast<int>(models_.size()) - 1;
}

int NavEnv::ScenarioIndex(const std::string& name_or_path) {
  for (int i = 0; i < num_scenarios(); ++i)
    if (models_[i]->scenario().name == name_or_path || models_[i]->scenario().source == name_or_path) return i;
  return AddScenario(LoadScenario(name_or_path, sim_.uav.radius));
}

std::vector<int> NavEnv::ScenarioPool(const std::string& name_or_pool) {
  std::vector<int> indices;
  for (const std::string& name : ExpandScenarioPool(name_or_pool)) indices.push_back(ScenarioIndex(name));
  return indices;
}

const WorldModel& NavEnv::model(int scenario) const {
  COOPNAV_THROW_UNLESS(scenario >= 0 && scenario < num_scenarios(),
                       "NavEnv: scenario index " << scenario << " out of range [0, " << num_scenarios() << ")");
  return *models_[scenario];
}

double NavEnv::GoalZScale(int scenario) const {
  const Scenario& s = model(scenario).scenario();
  return task_.obs.goal_z_by_height ? s.bounds_max.z() - s.bounds_min.z() : s.diagonal();
}

const WorldModel& NavEnv::current_model() const {
  COOPNAV_THROW_UNLESS(current_ >= 0, "NavEnv: no episode started (call Reset)");
  return *models_[current_];
}

const MultiAgentObs& NavEnv::Reset(std::uint64_t seed, const std::string& scenario, int variant) {
  return Reset(seed, ScenarioIndex(scenario), variant);
}

const MultiAgentObs& NavEnv::Reset(std::uint64_t seed, int scenario, int variant) {
  const WorldModel& m = model(scenario);
  COOPNAV_THROW_UNLESS(variant >= 0 && variant < static_cast<int>(m.variants().size()),
                       "NavEnv: " << m.scenario().name << ": variant " << variant << " out of range [0, "
                                  << m.variants().size() << ")");
  if (scenario != current_ || state_.num_agents() != m.num_agents()) {
    // A new scenario: size every per-agent buffer once; later Resets reuse them.
    state_ = m.MakeState();
    const int n = m.num_agents();
    const Scenario& s = m.scenario();
    memory_.assign(n, VisitMemory(s.bounds_min.head<2>(), s.bounds_max.head<2>(), task_.obs.memory));
    intervention_.Resize(n, s.bounds_min.head<2>(), s.bounds_max.head<2>());
    if (guide_) guide_->Resize(n, s.bounds_min.head<2>(), s.bounds_max.head<2>());
    windows_.assign(n, ObservationWindow(task_.obs.history, layout_.dim()));
    RewardContext ctx;
    ctx.theta = task_.obs.theta;
    ctx.rho_target = task_.obs.memory.rho_target;
    ctx.lidar_range = sim_.lidar.range;
    ctx.r_near = sim_.uav.r_near;
    ctx.d_max = s.diagonal();
    ctx.horizon = s.max_steps;
    tracker_ = std::make_unique<RewardTracker>(task_.reward, ctx);
    reward_inputs_.assign(n, AgentRewardInput{});
    command_.resize(n, kActionDim);
    StepResult& r = result_;
    r.obs.current.resize(n, layout_.dim());
    r.obs.history.assign(n, ObsMatrix(task_.obs.history, layout_.dim()));
    r.agent_rewards.setZero(n);
    r.terminated.assign(n, 0);
    r.truncated.assign(n, 0);
    r.info.reward_terms.assign(n, RewardBreakdown{});
    r.info.collisions.assign(n, {0, 0, 0});
    r.info.arrived.assign(n, 0);
    r.info.intervention_active.assign(n, 0);
    r.info.local_optima_triggered.assign(n, 0);
    r.info.local_optima.assign(n, LocalOptimaFlags{});
    r.info.dead_end.assign(n, 0);
    r.info.executed_actions.setZero(n, kActionDim);
    r.info.proposed_actions.setZero(n, kActionDim);
    r.info.safety.assign(n, SafetyOutcome{});
  }
  current_ = scenario;
  m.Reset(seed, variant, &state_);
  prev_sectors_ = state_.lidar_sectors;  // frame delta 0 at reset (S6)
  ComputePassages();
  prev_passages_ = passages_;
  const int n = num_agents();
  std::vector<double> d0(n);
  for (int i = 0; i < n; ++i) {
    memory_[i].Reset(state_.position[i]);
    d0[i] = (state_.goal[i] - state_.position[i]).norm();
  }
  intervention_.Reset(state_);
  tracker_->Reset(d0);
  StepResult& r = result_;
  r.team_reward = r.reward = 0.0;
  r.agent_rewards.setZero();
  r.done = state_.done;
  for (int i = 0; i < n; ++i) {
    r.terminated[i] = state_.arrived[i];
    r.truncated[i] = 0;
    r.info.reward_terms[i].fill(0.0);
    r.info.collisions[i] = {0, 0, 0};
    r.info.arrived[i] = state_.arrived[i];
    r.info.intervention_active[i] = 0;
    r.info.local_optima_triggered[i] = 0;
    r.info.local_optima[i] = LocalOptimaFlags{};
    r.info.dead_end[i] = 0;
  }
  r.info.team_terms.fill(0.0);
  r.info.executed_actions.setZero();
  r.info.proposed_actions.setZero();
  r.info.safety.assign(n, SafetyOutcome{});
  if (safety_) safety_->Reset(state_);
  if (guide_) guide_->Reset(state_);
  BuildObservations();
  CheckFiniteResult(r, layout_, current_model().scenario().name, 0, "NavEnv::Reset");
  for (int i = 0; i < n; ++i) windows_[i].Reset(r.obs.current.row(i).transpose());
  for (int i = 0; i < n; ++i) windows_[i].Ordered(&r.obs.history[i]);
  return r.obs;
}

void NavEnv::ComputePassages() {
  if (task_.obs.passage_half_width <= 0.0) return;
  const int n = num_agents();
  passages_.resize(n, kNumSectors);
  for (int i = 0; i < n; ++i)
    PassageSectors(state_.lidar_ranges.row(i).data(), sim_.lidar.num_rays, sim_.lidar.range,
                   task_.obs.passage_half_width, passages_.row(i).data(), &passage_points_);
}

void NavEnv::BuildObservations() {
  const Scenario& s = current_model().scenario();
  ObsScales scales{s.diagonal(), sim_.uav.v_max_xy, sim_.uav.v_max_z};
  if (task_.obs.goal_z_by_height) scales.d_z = GoalZScale(current_);
  if (task_.obs.lidar_log_r0 > 0.0) scales.lidar_log = sim_.lidar.range / task_.obs.lidar_log_r0;
  for (int i = 0; i < num_agents(); ++i) {
    AgentObsInput in;
    in.position = state_.position[i];
    in.velocity = state_.velocity[i];
    in.goal = state_.goal[i];
    in.sectors = state_.lidar_sectors.row(i).transpose();
    in.prev_sectors = prev_sectors_.row(i).transpose();
    SectorReadings passage, prev_passage;
    if (task_.obs.passage_half_width > 0.0) {
      passage = passages_.row(i).transpose();
      prev_passage = prev_passages_.row(i).transpose();
      in.lidar = &passage;
      in.prev_lidar = &prev_passage;
    }
    in.prev_action = state_.action[i];
    in.memory = memory_[i].Features(intervention_.trace(i).active);
    result_.obs.current.block<1, kObsDim>(i, 0) = BuildObservation(in, scales, task_.obs.theta).transpose();
    if (!layout_.is_paper()) BuildGuidedBlocks(i, s, result_.obs.current.row(i).data());
  }
}

void NavEnv::BuildGuidedBlocks(int i, const Scenario& s, float* row) {
  if (guided_.guide >= 0) EncodePathGuide(guide_->reading(i), guide_->lookahead(), s.diagonal(), row + guided_.guide);
  if (guided_.scan >= 0)
    FineLidarProfile(state_.lidar_ranges.row(i).data(), sim_.lidar.num_rays, sim_.lidar.range, task_.obs.scan->sectors,
                     row + guided_.scan);
  if (guided_.teammates >= 0)
    NearestTeammates(i, state_.position, state_.velocity, task_.obs.teammates->count, TeammateScalesFor(sim_),
                     row + guided_.teammates);
}

// One step in named stages (in the spirit of MuJoCo's mj_step1 / mj_step2): the policy's
// commands or the escape override (S8), the safety filter, the simulator, then per agent the
// local-optima monitor and the reward inputs, the rewards (S7) and the observations (S6).
const StepResult& NavEnv::Step(const Eigen::MatrixX3d& actions) {
  const int n = num_agents();
  COOPNAV_THROW_UNLESS(actions.rows() == n && actions.cols() == kActionDim,
                       "NavEnv::Step: actions must be (" << n << ", 3), got (" << actions.rows() << ", "
                                                         << actions.cols() << ")");
  // Every action is checked before anything moves: a rejected step leaves the environment as it was.
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < kActionDim; ++c)
      COOPNAV_THROW_UNLESS(std::isfinite(actions(i, c)),
                           "actions: agent " << i << " component " << c << " is not finite (" << actions(i, c) << ")");
  }
  for (int i = 0; i < n; ++i) CommandOrOverride(i, actions);
  const WorldModel& m = current_model();
  FilterCommands(m);
  SimulateStep(m);
  for (int i = 0; i < n; ++i) {
    const bool triggered = UpdateMonitor(i);
    RecordAgent(i, triggered);
  }
  tracker_->Compute(reward_inputs_, &rewards_);
  return FinishStep(m);
}

// Stage 1, per agent in index order: the clipped command, or while the agent's override runs the
// escape's action (TeamIntervention::Override).
void NavEnv::CommandOrOverride(int i, const Eigen::MatrixX3d& actions) {
  command_.row(i) = actions.row(i).cwiseMax(-1.0).cwiseMin(1.0);
  Eigen::Vector3d override_action;
  const bool overridden = intervention_.Override(i, state_, memory_[i], &override_action);
  result_.info.intervention_active[i] = overridden ? 1 : 0;  // info.dead_end: RecordAgent, after the diagnosis
  if (overridden) command_.row(i) = override_action.transpose();
}

// Stage 2: what the simulator would execute (its clipping, zero for an arrived agent), then the
// safety filter's correction when `safety.enabled`.
void NavEnv::FilterCommands(const WorldModel& m) {
  StepInfo& info = result_.info;
  for (int i = 0; i < num_agents(); ++i) {
    if (state_.arrived[i])
      info.proposed_actions.row(i).setZero();
    else
      info.proposed_actions.row(i) = command_.row(i).cwiseMax(-1.0).cwiseMin(1.0);
  }
  if (safety_) {
    command_ = info.proposed_actions;
    safety_->Apply(m, state_, &command_, &info.safety);
  }
}

// Stage 3: the simulator step, each flying agent's scan into its sensed map, the passages.
void NavEnv::SimulateStep(const WorldModel& m) {
  prev_sectors_ = state_.lidar_sectors;
  m.Step(command_, &state_);
  intervention_.Observe(state_);
  if (guide_) guide_->Update(state_);
  if (task_.obs.passage_half_width > 0.0) {
    prev_passages_.swap(passages_);
    ComputePassages();
  }
}

// Stage 4a, agent i: its visitation memory, then the local-optima monitor (S8) with its motion:
// diagnosis, the escape chosen on a trigger, the approach and the release
// (TeamIntervention::Diagnose). True if the diagnosis triggered at this step.
bool NavEnv::UpdateMonitor(int i) {
  const Eigen::Vector2d moved = state_.position[i].head<2>() - memory_[i].window_positions().back();
  memory_[i].Visit(state_.position[i]);
  return intervention_.Diagnose(i, state_, memory_[i], moved);
}

// Stage 4b, agent i: its step record in the info and its reward inputs (S7).
void NavEnv::RecordAgent(int i, bool triggered) {
  StepInfo& info = result_.info;
  const Eigen::Vector3d to_goal = state_.goal[i] - state_.position[i];
  const double d = to_goal.norm();
  info.local_optima_triggered[i] = triggered ? 1 : 0;
  const InterventionTrace trace = intervention_.trace(i);
  info.local_optima[i] = trace.flags;
  info.dead_end[i] = trace.heading.dead_end ? 1 : 0;
  info.collisions[i] = state_.collided[i];
  info.arrived[i] = state_.arrived[i];
  info.executed_actions.row(i) = state_.action[i].transpose();

  AgentRewardInput& in = reward_inputs_[i];
  in.distance = d;
  in.to_goal = to_goal;
  in.velocity = state_.velocity[i];
  in.sectors = state_.lidar_sectors.row(i).transpose();
  in.min_range = in.sectors.minCoeff() * sim_.lidar.range;
  if (task_.reward.vertical_proximity) {
    const Scenario& s = current_model().scenario();
    const double z = state_.position[i].z();
    in.min_range = std::min({in.min_range, z - s.bounds_min.z(), s.bounds_max.z() - z});
  }
  in.previous_visits = memory_[i].current_previous_visits();
  in.unique_ratio = memory_[i].UniqueRatio();
  in.local_optima_triggered = triggered;
  in.safety_correction = info.safety[i].correction * info.safety[i].correction;
  in.collided = state_.collided[i];
  in.arrived = state_.arrived[i] != 0;
  in.arrival_step = state_.arrival_step[i];
}

// Stage 5: the rewards into the result, the termination flags, the observations and the windows.
const StepResult& NavEnv::FinishStep(const WorldModel& m) {
  const int n = num_agents();
  StepInfo& info = result_.info;
  StepResult& r = result_;
  r.team_reward = rewards_.team_total;
  r.reward = rewards_.total;
  r.agent_rewards = rewards_.agent_total;
  info.reward_terms = rewards_.agent;
  info.team_terms = rewards_.team;
  r.done = state_.done;
  const bool collision_end = state_.done && !state_.truncated && !state_.AllArrived();
  for (int i = 0; i < n; ++i) {
    r.terminated[i] = (state_.arrived[i] || collision_end) ? 1 : 0;
    r.truncated[i] = (state_.truncated && !state_.arrived[i]) ? 1 : 0;
  }
  BuildObservations();
  CheckFiniteResult(r, layout_, m.scenario().name, state_.step, "NavEnv::Step");
  for (int i = 0; i < n; ++i) {
    windows_[i].Push(r.obs.current.row(i).transpose());
    windows_[i].Ordered(&r.obs.history[i]);
  }
  return r;
}

}  // namespace coopnav
