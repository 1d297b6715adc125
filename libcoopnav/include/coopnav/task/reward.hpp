// The reward (SPEC S7; paper eqs. (reward_ind) for r_i and (reward_team) for r_team). Every term
// is its own pure function so each can be tested on a hand-made situation; RewardTracker holds
// the per-episode state (best distance, initial distances, once-only bonuses) and fills the
// per-agent and team breakdowns. The critic's scalar is r_t = r_team + sum_i r_i (eq. reward_total).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "coopnav/env/world.hpp"
#include "coopnav/obs/layout.hpp"

namespace coopnav {

// Coefficients of eqs. (reward_ind) and (reward_team). The paper gives none numerically; the
// defaults are ours (docs/task.md explains the scale): per-step shaping O(0.1-1), arrival
// bonuses O(10), collision penalties O(1-5). data/configs/task.json holds the same values.
struct RewardConfig {
  // Individual progress: w_d * Delta d* - w_p * d_t.
  double w_d = 1.0;     // per metre of improvement over the best distance so far
  double w_p = 0.005;   // per metre of goal distance, every step
  // Corridor compensation w_p d beta kappa + w_c kappa, only while the goal is occluded.
  double beta = 0.5;    // share of the distance penalty given back in a corridor
  double w_c = 0.05;    // weak forward signal inside a corridor
  // Exploration.
  double w_n = 0.05;    // novelty w_n / sqrt(n + 1)
  double w_l = 0.5;     // loop penalty w_l * max(0, rho_0 - rho)
  // Proximity: w_s1 (tau_1 - d_l)^+ + w_s2 (tau_2 - d_l)^+, d_l in metres.
  double w_s1 = 0.2;    // per metre inside tau_1
  double tau_1 = 1.5;   // m
  double w_s2 = 1.0;    // per metre inside tau_2
  double tau_2 = 0.8;   // m
  // d_l = min(LiDAR, z - floor, ceiling - z) instead of the LiDAR alone (S7): the horizontal
  // LiDAR never sees floor or ceiling, so without it a drift in altitude is felt only at contact.
  // A deviation from S7, off by default (notebook/notebook.md).
  bool vertical_proximity = false;
  // Goal alignment w_align alpha + w_prog Delta p alpha.
  double w_align = 0.05;
  double w_prog = 5.0;
  // Local optima diagnosis (S8), paid at each trigger.
  double w_opt = 1.0;
  // Collision penalty per event type and step.
  double p_static = 2.0;
  double p_agent = 3.0;
  double p_dynamic = 3.0;
  // Arrival milestones, once each per agent.
  double r_progressive = 2.0;         // progress 1 - d/d_0 reaches progressive_fraction
  double progressive_fraction = 0.5;
  double r_near = 3.0;                // d < r_near of the UAV config
  double r_arrive = 10.0;             // d < r_goal
  // Team (eq. reward_team): c_1 s_t - c_2 delta_t - c_3 Delta T / T + b_event.
  double c_1 = 0.1;
  double c_2 = 0.1;
  double c_3 = 5.0;
  double b_all_arrived = 20.0;
  double b_all_near = 5.0;
  double b_all_progressive = 2.0;
  double b_team_collision = 1.0;      // subtracted on any collision of any agent in the step
  // Safety-filter correction (not the paper's; docs/task.md, "Safety filter"): -w_safe ||u - u_f||^2
  // per step, u the proposed and u_f the filtered normalised command, so the policy learns to need
  // the filter less. 0 with the filter off.
  double w_safe = 0.0;
};

enum class RewardTerm : int {
  kProgress = 0,   // w_d Delta d*
  kDistance,       // -w_p d_t
  kCorridor,       // w_p d_t beta kappa + w_c kappa
  kNovelty,        // w_n / sqrt(n + 1)
  kLoop,           // -w_l max(0, rho_0 - rho)
  kProximity,      // -(w_s1 (tau_1 - d_l)^+ + w_s2 (tau_2 - d_l)^+)
  kAlignment,      // w_align alpha + w_prog Delta p alpha
  kLocalOptima,    // -w_opt I[opt]
  kCollision,      // -p_col
  kArrival,        // milestone bonuses
  kSafety,         // -w_safe ||u - u_f||^2 (safety filter)
  kCount
};
inline constexpr int kNumRewardTerms = static_cast<int>(RewardTerm::kCount);
const char* ToString(RewardTerm term);

enum class TeamRewardTerm : int {
  kSync = 0,       // c_1 s_t
  kSpread,         // -c_2 delta_t
  kArrivalGap,     // -c_3 Delta T / T, once
  kEvents,         // all arrived / all near / all progressive, once each
  kTeamCollision,  // -b_team_collision on any collision
  kCount
};
inline constexpr int kNumTeamRewardTerms = static_cast<int>(TeamRewardTerm::kCount);
const char* ToString(TeamRewardTerm term);

using RewardBreakdown = std::array<double, kNumRewardTerms>;
using TeamRewardBreakdown = std::array<double, kNumTeamRewardTerms>;
double Sum(const RewardBreakdown& b);
double Sum(const TeamRewardBreakdown& b);

// ---- individual terms (eq. reward_ind) ----------------------------------------------------
// Delta d* = max(0, best - d), the improvement over the best distance so far.
double ProgressReward(const RewardConfig& c, double best_distance, double distance);
double DistancePenalty(const RewardConfig& c, double distance);
// "Goal occluded": the reading of the sector holding the goal direction is shorter than the
// horizontal goal distance. `range` is the LiDAR range (m) that normalises the readings.
bool GoalOccluded(const SectorReadings& sectors, double range, const Eigen::Vector3d& to_goal);
// kappa = [occluded] clip(0.5 sum_{k=0..3} b_k b_{k+4}, 0, 1): opposite sectors both blocked.
double CorridorKappa(const SectorReadings& sectors, double theta, bool goal_occluded);
double CorridorReward(const RewardConfig& c, double distance, double kappa);
double NoveltyReward(const RewardConfig& c, int previous_visits);
double LoopPenalty(const RewardConfig& c, double unique_ratio, double rho_target);
double ProximityPenalty(const RewardConfig& c, double min_range);
// alpha = cos(v, goal direction) when the goal is visible, 0 when occluded or either is ~0.
double GoalAlignment(const Eigen::Vector3d& velocity, const Eigen::Vector3d& to_goal, bool goal_occluded);
// Delta p = (d_{t-1} - d_t) / d_0.
double AlignmentReward(const RewardConfig& c, double alpha, double delta_progress);
double LocalOptimaPenalty(const RewardConfig& c, bool triggered);
double CollisionPenalty(const RewardConfig& c, const std::array<char, kNumCollisionTypes>& collided);
// -w_safe * ||u - u_f||^2, given the squared correction of the safety filter.
double SafetyCorrectionPenalty(const RewardConfig& c, double squared_correction);

// Which once-only milestones were paid.
struct ArrivalMilestones {
  bool progressive = false;
  bool near = false;
  bool arrived = false;
};
// Pays every milestone reached for the first time (several at once if one step crosses them).
double ArrivalReward(const RewardConfig& c, double distance, double initial_distance, double r_near,
                     bool arrived, ArrivalMilestones* paid);

// ---- team terms (eq. reward_team) ---------------------------------------------------------
// p_i = clip(1 - d_i / d_0,i, 0, 1).
double NormalisedProgress(double distance, double initial_distance);
// c_1 min_i p_i.
double TeamSyncReward(const RewardConfig& c, const std::vector<double>& distances,
                      const std::vector<double>& initial_distances);
// -c_2 (max_i d_i - min_i d_i) / d_max.
double TeamSpreadPenalty(const RewardConfig& c, const std::vector<double>& distances, double d_max);
// -c_3 (t_last - t_first) / T.
double ArrivalGapPenalty(const RewardConfig& c, int first_arrival_step, int last_arrival_step, int horizon);

struct TeamMilestones {
  bool all_arrived = false;
  bool all_near = false;
  bool all_progressive = false;
};
double TeamEventBonus(const RewardConfig& c, bool all_arrived, bool all_near, bool all_progressive,
                      TeamMilestones* paid);
double TeamCollisionPenalty(const RewardConfig& c, bool any_collision);

// ---- the per-episode tracker ---------------------------------------------------------------
// Constants the reward needs from the other configs.
struct RewardContext {
  double theta = 0.25;       // normalised occlusion threshold (ObsConfig)
  double rho_target = 0.35;  // rho_0 (MemoryConfig)
  double lidar_range = 12.0; // m
  double r_near = 3.0;       // m
  double d_max = 1.0;        // m, diagonal of the bounds
  int horizon = 500;         // T
};

// One agent's situation after a step.
struct AgentRewardInput {
  double distance = 0.0;                                // d_t, m
  Eigen::Vector3d to_goal = Eigen::Vector3d::Zero();    // goal - position, m
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();   // m/s, after the step
  SectorReadings sectors = SectorReadings::Ones();
  double min_range = 12.0;                              // d_l, m
  int previous_visits = 0;                              // n_t
  double unique_ratio = 1.0;                            // rho_t
  bool local_optima_triggered = false;
  double safety_correction = 0.0;                       // ||u - u_f||^2 of the safety filter
  std::array<char, kNumCollisionTypes> collided{};
  bool arrived = false;                                 // after the step
  int arrival_step = -1;
};

struct StepRewards {
  std::vector<RewardBreakdown> agent;  // (N) per term
  Eigen::VectorXd agent_total;         // (N) r_i
  TeamRewardBreakdown team{};
  double team_total = 0.0;             // r_team
  double total = 0.0;                  // r_t = r_team + sum_i r_i
};

class RewardTracker {
 public:
  RewardTracker(const RewardConfig& config, const RewardContext& context);
  const RewardConfig& config() const { return config_; }
  const RewardContext& context() const { return context_; }

  // Starts an episode; `initial_distances` are d_0,i.
  void Reset(const std::vector<double>& initial_distances);
  // Fills `out` for one step. An agent that arrived at an earlier step gets no individual
  // reward any more (it hovers and its actions are ignored); the team terms still see it.
  void Compute(const std::vector<AgentRewardInput>& agents, StepRewards* out);

 private:
  RewardConfig config_;
  RewardContext context_;
  std::vector<double> initial_, best_, previous_;
  std::vector<char> was_arrived_;
  std::vector<ArrivalMilestones> milestones_;
  TeamMilestones team_milestones_;
  bool gap_paid_ = false;
  std::vector<double> distances_;  // scratch
};

}  // namespace coopnav
