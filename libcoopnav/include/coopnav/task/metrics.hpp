// Evaluation metrics of S12 over finished episodes, shared by scripted rollouts, the evaluator
// and the experiment runner: eta (all agents arrived within T), xi (any collision), mean terminal
// distance, arrival gap, per-agent success, SPL, intervention rate, episode length, gate weights;
// and ours beyond S12: SCT, makespan, who flew the agent-steps, the outcome split with the
// deadlock rule (docs/task.md, "Metrics").
// Rates get Wilson 95% intervals; means get percentile-bootstrap 95% intervals.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace coopnav {

// Who flew an agent-step: the policy's command unchanged, the policy's command corrected by the
// safety filter, the escape override (corrected or not), or nobody (the agent had arrived before
// the step and hovers). Every agent-step is exactly one of them.
enum class Flown { kPolicy = 0, kFilter, kOverride, kAtGoal };
constexpr int kNumFlown = 4;
// "policy", "filter", "override", "at_goal" (the JSON keys of `flown_by`).
const char* FlownName(Flown who);

// How an episode ended, one per episode: every agent arrived; else the type of its first
// collision event (static, agent, dynamic; in one step the first in that order); else a deadlock
// (DeadlockMonitor) if one was flagged; else the horizon ran out (timeout).
enum class EpisodeOutcome { kArrived = 0, kStaticCollision, kAgentCollision, kDynamicCollision, kDeadlock, kTimeout };
constexpr int kNumOutcomes = 6;
// "arrived", "static", "agent", "dynamic", "deadlock", "timeout" (the JSON keys of `outcomes`).
const char* OutcomeName(EpisodeOutcome outcome);

// The deadlock rule (docs/task.md, "Metrics"). Defaults: 0.5 m in 50 steps (5 s at dt 0.1 s, 10 m
// of flight at full speed).
struct DeadlockConfig {
  double progress = 0.5;  // m of net progress towards its goal an agent must make within the window
  int window = 50;        // steps
};

// Watches an episode for a team deadlock. Step t >= window is deadlocked when at least one agent
// has not arrived by step t and every agent that has not arrived made less than `progress` metres
// of net progress over the last `window` steps: d_i(t - window) - d_i(t) < progress, d_i the
// distance (3-D, metres) from agent i to its goal. Agents arrived by step t do not count. The
// first deadlocked step is flagged; the episode goes on (it is not ended).
class DeadlockMonitor {
 public:
  explicit DeadlockMonitor(DeadlockConfig config = {});
  // The episode's start: each agent's distance to its goal at step 0, (N) metres.
  void Reset(const std::vector<double>& distance);
  // After each step, in order: the distances (N) and the arrival flags (N) after it.
  void Step(const std::vector<double>& distance, const std::vector<char>& arrived);
  int first_step() const { return first_step_; }  // the first deadlocked step; -1 if none yet

 private:
  DeadlockConfig config_;
  int step_ = 0;
  int first_step_ = -1;
  std::vector<std::vector<double>> history_;  // (window + 1, N) distances, a ring indexed by step
};

// What one finished episode produced.
struct EpisodeRecord {
  std::string scenario;
  std::string variant;                    // e.g. "p1/rev"
  int steps = 0;                          // episode length
  std::vector<char> arrived;              // (N)
  std::vector<int> arrival_step;          // (N) -1 if not arrived
  std::vector<double> terminal_distance;  // (N) metres to the goal at the end
  std::vector<double> path_length;        // (N) metres flown
  std::vector<double> shortest_path;      // (N) A* length start -> goal, metres (0 if unknown)
  // (N) T_ref of SCT: shortest_path flown at full horizontal speed, shortest_path / (v_max_xy dt),
  // steps (not rounded; 0 if unknown). Empty = unknown for every agent.
  std::vector<double> reference_steps;
  std::vector<int> collisions;            // (N) collision events of any type
  // Team collision events by type (env CollisionType order: static, agent, dynamic), and how
  // many of all events happened while the intervention was flying the agent (diagnostics).
  std::array<int, 3> collisions_by_type{};
  int overridden_collisions = 0;
  std::vector<int> intervention_steps;    // (N) steps with the intervention overriding the policy
  std::vector<int> safety_steps;          // (N) steps the safety filter changed the command (empty = none)
  double safety_correction_sum = 0.0;     // sum over agent-steps of ||u - u_f|| (normalised units)
  std::vector<std::vector<double>> gate_weight_sum;  // (N, experts) summed over steps (empty if none)
  // Agent-steps by who flew them (Flown order); they sum to steps x N when recorded (all 0: not recorded).
  std::array<int, kNumFlown> flown_steps{};
  // The CollisionType of the episode's first collision event (-1: none recorded; a record without
  // it but with collisions takes the first type in CollisionType order with an event).
  int first_collision_type = -1;
  int deadlock_step = -1;  // DeadlockMonitor's first deadlocked step, -1 if none

  int num_agents() const { return static_cast<int>(arrived.size()); }
  bool AllArrived() const;
  bool AnyCollision() const;
  // Last minus first arrival step; only meaningful when AllArrived().
  int ArrivalGap() const;
  // The last arrival step, max_i t_i; only meaningful when AllArrived().
  int Makespan() const;
  // Agent i's SCT term, S_i T_ref,i / max(T_i, T_ref,i), T_i its arrival step (0 when it did not
  // arrive or T_ref,i is unknown).
  double Sct(int i) const;
  EpisodeOutcome Outcome() const;
};

struct Interval {
  double lo = 0.0, hi = 0.0;
};

// Wilson score interval for `successes` out of `n` at 95% (z = 1.96); [0, 1] when n = 0.
Interval WilsonInterval(int successes, int n, double z = 1.959963984540054);

// Percentile bootstrap interval of the mean at 95%, from `resamples` resamples drawn with a
// generator seeded by `seed` (so the interval is reproducible). {0, 0} for an empty sample.
Interval BootstrapMeanInterval(const std::vector<double>& values, int resamples = 2000, std::uint64_t seed = 12345);

// Percentile bootstrap interval at 95% of a ratio of sums, sum(numerators) / sum(denominators),
// resampling the (numerator, denominator) pairs together (episodes, for a rate over steps such as
// the intervention rate). Same generator and resample order as BootstrapMeanInterval, so with
// equal denominators the two agree. {0, 0} for an empty sample; a resample whose denominators sum
// to 0 counts as 0.
Interval BootstrapRatioInterval(const std::vector<double>& numerators, const std::vector<double>& denominators,
                                int resamples = 2000, std::uint64_t seed = 12345);

// The one definition of the intervention rate (S12), and of the safety filter's rate alike: the
// agent-steps with the override (or a filter correction) over all agent-steps, steps x agents,
// arrived agents' hovering steps included. 0 without steps. Evaluation summaries, the trainers'
// episode logs and the experiment tables all use it.
double AgentStepRate(double flagged_agent_steps, double agent_steps);

struct MetricSummary {
  int episodes = 0;
  int all_arrived_episodes = 0;  // eta's numerator
  int collision_episodes = 0;    // xi's numerator
  double eta = 0.0;
  Interval eta_ci;
  double xi = 0.0;
  Interval xi_ci;
  double terminal_distance = 0.0;  // mean over agents and episodes, metres
  Interval terminal_distance_ci;
  double arrival_gap = 0.0;        // mean over all-arrived episodes, steps (0 if none)
  Interval arrival_gap_ci;
  int arrival_gap_episodes = 0;
  double spl = 0.0;                // mean over agents and episodes of S_i * l_i / max(p_i, l_i)
  Interval spl_ci;
  double intervention_rate = 0.0;  // overridden agent-steps / agent-steps
  Interval intervention_rate_ci;   // bootstrap over episodes (BootstrapRatioInterval)
  // Safety filter: corrected agent-steps / agent-steps, and the mean ||u - u_f|| over corrected
  // agent-steps (0 if none); both 0 with the filter off.
  double safety_rate = 0.0;
  double safety_correction = 0.0;
  double episode_length = 0.0;     // mean steps
  Interval episode_length_ci;
  // Fraction of episodes with at least one collision of each type (static, agent, dynamic).
  std::array<double, 3> xi_by_type{};
  // Collision events while the intervention overrode the policy / all collision events (0 if none).
  double overridden_collision_share = 0.0;
  // Ours beyond S12 (docs/task.md, "Metrics"):
  double sct = 0.0;                // mean over agents and episodes of EpisodeRecord::Sct, as SPL
  Interval sct_ci;                 // bootstrap over agent-episodes
  double makespan = 0.0;           // mean over all-arrived episodes (arrival_gap_episodes), steps (0 if none)
  Interval makespan_ci;            // bootstrap over those episodes
  // Shares of all agent-steps (steps x agents) by who flew them (Flown order; they sum to 1 over
  // recorded episodes; the override's share is intervention_rate), bootstrap over episodes.
  std::array<double, kNumFlown> flown_share{};
  std::array<Interval, kNumFlown> flown_share_ci{};
  // Episodes by outcome (EpisodeOutcome order), their share and Wilson intervals; the arrived
  // share is eta.
  std::array<int, kNumOutcomes> outcome_episodes{};
  std::array<double, kNumOutcomes> outcome_rate{};
  std::array<Interval, kNumOutcomes> outcome_ci{};
  // Episodes in which a deadlock was flagged, whatever their outcome, and their share (Wilson).
  int deadlock_episodes = 0;
  double deadlock_rate = 0.0;
  Interval deadlock_ci;
  std::vector<double> per_agent_success;               // (N)
  std::vector<Interval> per_agent_success_ci;          // (N) Wilson
  std::vector<std::vector<double>> mean_gate_weights;  // (N, experts), per-step means; empty if none
};

MetricSummary Summarize(const std::vector<EpisodeRecord>& episodes);

}  // namespace coopnav
