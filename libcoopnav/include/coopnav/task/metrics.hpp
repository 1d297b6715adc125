// Evaluation metrics of S12 over finished episodes, shared by scripted rollouts, the evaluator
// and the experiment runner: eta (all agents arrived within T), xi (any collision), mean terminal
// distance, arrival gap, per-agent success, SPL, intervention rate, episode length, gate weights.
// Rates get Wilson 95% intervals; means get percentile-bootstrap 95% intervals.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace coopnav {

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
  std::vector<int> collisions;            // (N) collision events of any type
  // Team collision events by type (env CollisionType order: static, agent, dynamic), and how
  // many of all events happened while the intervention was flying the agent (diagnostics).
  std::array<int, 3> collisions_by_type{};
  int overridden_collisions = 0;
  std::vector<int> intervention_steps;    // (N) steps with the intervention overriding the policy
  std::vector<int> safety_steps;          // (N) steps the safety filter changed the command (empty = none)
  double safety_correction_sum = 0.0;     // sum over agent-steps of ||u - u_f|| (normalised units)
  std::vector<std::vector<double>> gate_weight_sum;  // (N, experts) summed over steps (empty if none)

  int num_agents() const { return static_cast<int>(arrived.size()); }
  bool AllArrived() const;
  bool AnyCollision() const;
  // Last minus first arrival step; only meaningful when AllArrived().
  int ArrivalGap() const;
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
  std::vector<double> per_agent_success;               // (N)
  std::vector<Interval> per_agent_success_ci;          // (N) Wilson
  std::vector<std::vector<double>> mean_gate_weights;  // (N, experts), per-step means; empty if none
};

MetricSummary Summarize(const std::vector<EpisodeRecord>& episodes);

}  // namespace coopnav
