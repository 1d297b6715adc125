// The RL-facing multi-agent environment over the simulator, with PettingZoo parallel-API
// semantics: every agent acts every step; Reset returns the observations; Step returns
// observations, rewards (team scalar and per agent), per-agent terminated/truncated flags and
// an info record. It ties together the observation builder (S6), the rewards (S7) and the
// local-optima monitor with its execution-level override (S8).
//
//   NavEnv env(SimConfig{}, TaskConfig{});
//   const int maze = env.AddScenario(LoadScenario("maze_05"));
//   const MultiAgentObs* obs = &env.Reset(/*seed=*/1, maze, /*variant=*/0);
//   Eigen::MatrixX3d actions(env.num_agents(), 3);
//   while (!env.done()) { policy.Act(*obs, rng, &actions); obs = &env.Step(actions).obs; }
//
// The executed action (clipped, or the override while the intervention is active, then the safety
// filter's correction when `safety.enabled`; zero for an arrived agent) is what
// `info.executed_actions` and the next observation report. `info.proposed_actions` is the same
// before the filter. The action every buffer stores is `buffer_actions()`: the executed one, or the
// proposed one with the filter on and `safety.replay_action = "proposed"` (the filtered-MDP view:
// the critic learns what proposing an action leads to).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "coopnav/env/world.hpp"
#include "coopnav/obs/observation.hpp"
#include "coopnav/task/config.hpp"
#include "coopnav/task/path_guide.hpp"
#include "coopnav/intervention/team_intervention.hpp"

namespace coopnav {

struct StepInfo {
  std::vector<RewardBreakdown> reward_terms;                  // (N) individual terms
  TeamRewardBreakdown team_terms{};                           // team terms
  std::vector<std::array<char, kNumCollisionTypes>> collisions;  // (N) events of this step by type
  std::vector<char> arrived;                                  // (N) 0/1, never cleared in an episode
  std::vector<char> intervention_active;                      // (N) this step's action was overridden
  std::vector<char> local_optima_triggered;                   // (N) diagnosis triggered at this step
  std::vector<LocalOptimaFlags> local_optima;                 // (N) raw conditions at this step
  std::vector<char> dead_end;                                 // (N) escape chosen in dead-end mode
  Eigen::MatrixX3d executed_actions;                          // (N, 3) what the simulator executed
  Eigen::MatrixX3d proposed_actions;                          // (N, 3) the same before the safety filter
  std::vector<SafetyOutcome> safety;                          // (N) the filter's work (all default when off)
};

// StepInfo's fields by name, for code that copies every field out (the Python binding's info
// arrays): each is `width` values per agent, or for the team, of 0/1 flags or real numbers.
// Every field but `local_optima`, whose flags (LocalOptimaFlags, task/intervention.hpp) are
// listed with their own struct.
struct StepInfoField {
  const char* name;  // the key of the Python infos ("intervention" is intervention_active)
  bool per_agent;    // one entry per agent, (N, width); false: one for the team, (width)
  int width;         // values per entry; 0: a single value (no axis of its own)
  bool flag;         // 0/1 values, else real numbers
  // Value k (0 for a single value) of `agent`'s entry (the team's: `agent` unused).
  double (*value)(const StepInfo& info, int agent, int k);
};
// In StepInfo's member order.
const std::vector<StepInfoField>& StepInfoFields();

struct StepResult {
  MultiAgentObs obs;               // observations after the step
  double team_reward = 0.0;        // r_team, eq. (reward_team)
  double reward = 0.0;             // r_t = r_team + sum_i r_i, the critic's scalar (eq. reward_total)
  Eigen::VectorXd agent_rewards;   // (N) r_i, eq. (reward_ind)
  std::vector<char> terminated;    // (N) arrived (or ended by a collision with terminate_on_collision)
  std::vector<char> truncated;     // (N) horizon reached before arriving
  bool done = false;               // the episode is over; call Reset
  StepInfo info;
};

class NavEnv {
 public:
  NavEnv(const SimConfig& sim = {}, const TaskConfig& task = {});
  ~NavEnv();
  NavEnv(NavEnv&&) noexcept;
  NavEnv& operator=(NavEnv&&) noexcept;

  // Registers a scenario and returns its index (scenarios are kept, each with its WorldModel).
  int AddScenario(Scenario scenario);
  // Index of a registered scenario by name, loading `name_or_path` (built-in or file) if new.
  int ScenarioIndex(const std::string& name_or_path);
  // The indices of a scenario pool's members (ExpandScenarioPool), each loaded if new.
  std::vector<int> ScenarioPool(const std::string& name_or_pool);
  int num_scenarios() const { return static_cast<int>(models_.size()); }
  const WorldModel& model(int scenario) const;
  // Metres per unit of observation index 2 (goal_z - z) in `scenario`: d_max (S6), or the
  // flight volume's height with obs.goal_z_by_height.
  double GoalZScale(int scenario) const;

  // Starts an episode of `scenario` with pair variant `variant` (index into its Variants()).
  const MultiAgentObs& Reset(std::uint64_t seed, int scenario, int variant);
  const MultiAgentObs& Reset(std::uint64_t seed, const std::string& scenario, int variant);
  // One team step; `actions` is (N, 3). Throws before the first Reset and after the episode ended.
  const StepResult& Step(const Eigen::MatrixX3d& actions);

  bool started() const { return current_ >= 0; }
  bool done() const { return state_.done; }
  int num_agents() const { return state_.num_agents(); }
  int current_scenario() const { return current_; }
  const WorldModel& current_model() const;
  const WorldState& state() const { return state_; }
  // The escape candidates last scored for `agent` (kept while its override runs; diagnostics such
  // as example_trajectory_probe).
  const EscapeChoice& escape(int agent) const { return intervention_.escape(agent); }
  const MultiAgentObs& observations() const { return result_.obs; }
  // The blocks of every observation row (ObservationLayout of the task's obs config).
  const ObsLayout& obs_layout() const { return layout_; }
  const StepResult& last_step() const { return result_; }
  // LiDAR sectors of the previous step, the other half of the frame delta (S6).
  const RowMatrixXf& previous_sectors() const { return prev_sectors_; }
  const VisitMemory& memory(int agent) const { return memory_[agent]; }
  // The path guide of the observation's "guide" block (obs.guide; nullptr without).
  const PathGuide* guide() const { return guide_.get(); }
  // The agent's own map of its returns (with intervention.planner; nullptr without).
  const SensedMap* sensed_map(int agent) const { return intervention_.sensed_map(agent); }
  // The agent's intervention after the last step: diagnosis, schedule, heading.
  InterventionTrace intervention(int agent) const { return intervention_.trace(agent); }
  const SimConfig& sim_config() const { return sim_; }
  const TaskConfig& task_config() const { return task_; }
  // Agent-steps with the override since the last Reset (the rate: AgentStepRate, task/metrics.hpp).
  int override_steps() const { return intervention_.override_steps(); }
  // What the replay and demo buffers store for the last step (see the top of this file).
  const Eigen::MatrixX3d& buffer_actions() const;

 private:
  // The stages of Step, in order (nav_env.cpp).
  void CommandOrOverride(int agent, const Eigen::MatrixX3d& actions);
  void FilterCommands(const WorldModel& m);
  void SimulateStep(const WorldModel& m);
  bool UpdateMonitor(int agent);
  void RecordAgent(int agent, bool triggered);
  const StepResult& FinishStep(const WorldModel& m);
  void BuildObservations();
  void BuildGuidedBlocks(int agent, const Scenario& s, float* row);  // the blocks after index 32
  void ComputePassages();  // passages_ from the current scan (obs.passage_half_width > 0)

  SimConfig sim_;
  TaskConfig task_;
  ObsLayout layout_;
  struct GuidedBlocks {
    int guide = -1, scan = -1, teammates = -1;  // first index of each block in layout_, -1 if absent
  } guided_;
  std::vector<std::unique_ptr<WorldModel>> models_;
  int current_ = -1;
  WorldState state_;
  RowMatrixXf prev_sectors_;
  RowMatrixXf passages_, prev_passages_;  // (N, 8) with obs.passage_half_width > 0 (PassageSectors)
  std::vector<Eigen::Vector2d> passage_points_;
  std::vector<VisitMemory> memory_;
  std::unique_ptr<PathGuide> guide_;  // obs.guide
  // The monitors, escapes and sensed maps, and the override and release rules (S8).
  TeamIntervention intervention_;
  std::vector<ObservationWindow> windows_;
  std::unique_ptr<RewardTracker> tracker_;
  std::vector<AgentRewardInput> reward_inputs_;
  StepRewards rewards_;
  std::unique_ptr<SafetyFilter> safety_;  // null when safety.enabled is false
  Eigen::MatrixX3d command_;
  StepResult result_;
};

}  // namespace coopnav
