// Rollouts of a policy over a scenario's pair variants and the metrics of S12 that need no
// learning: eta, xi, mean terminal distance, arrival gap and intervention rate. Behind
// `coopnav-inspect rollout` (apps/rollout_cli.hpp).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "coopnav/env/config.hpp"
#include "coopnav/task/config.hpp"
#include "coopnav/task/metrics.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/policy.hpp"

namespace coopnav {

class ReplayRecorder;  // task/replay.hpp

// One rollout episode: the shared S12 record (task/metrics.hpp) plus what only rollouts keep.
struct RolloutEpisode {
  EpisodeRecord record;
  std::uint64_t seed = 0;
  double team_return = 0.0;                                // sum over steps of r_t
  std::vector<std::vector<Eigen::Vector3d>> trajectories;  // (N, steps + 1) if recorded
};

struct RolloutReport {
  std::string scenario;
  std::string policy;
  bool intervention = false;
  bool safety = false;             // the safety filter flew (task.safety.enabled)
  int episodes = 0;
  double eta = 0.0;                // fraction of episodes where every agent arrived within T
  double xi = 0.0;                 // fraction of episodes with any collision
  double terminal_distance = 0.0;  // m, mean of EpisodeRecord::terminal_distance
  double arrival_gap = 0.0;        // steps, mean over all-arrived episodes; NaN if none
  double intervention_rate = 0.0;  // overridden agent-steps / agent-steps (Summarize)
  MetricSummary summary;           // every S12 metric with its interval
  std::vector<RolloutEpisode> records;
};

// Runs `episodes` episodes of `policy` in `env`'s scenario `scenario`, episode e on pair
// variant e mod (number of variants) with seed SplitMix64-derived from `seed` and e.
// `record_episode` >= 0 keeps that episode's trajectories; a non-null `replay` records every
// episode step by step for the replay page.
// The end-of-episode fields of `record` from the finished episode's world state: steps,
// arrived, arrival_step, terminal_distance, collisions (per agent) and collisions_by_type.
// Shared by the evaluator and the trainer.
void RecordEpisodeEnd(const WorldState& state, EpisodeRecord* record);
// Adds one step's safety-filter work (StepInfo::safety) to `record`'s safety fields.
void RecordSafetyStep(const StepInfo& info, EpisodeRecord* record);

RolloutReport RunRollouts(NavEnv* env, int scenario, Policy* policy, int episodes, std::uint64_t seed,
                          int record_episode = -1, ReplayRecorder* replay = nullptr);
// The same over a pool of scenarios (NavEnv::ScenarioPool): episode e flies member e mod S on
// that member's variant (e / S) mod V, so a pool of one is the call above.
RolloutReport RunRollouts(NavEnv* env, const std::vector<int>& scenarios, Policy* policy, int episodes,
                          std::uint64_t seed, int record_episode = -1, ReplayRecorder* replay = nullptr);

struct RolloutOptions {
  std::string scenario = "maze_01";  // built-in name or path
  std::string policy = "greedy";     // random | greedy
  bool intervention = true;
  int episodes = 20;
  std::uint64_t seed = 0;
  int record_episode = -1;           // keep this episode's trajectories (for the SVG)
  SimConfig sim;
  TaskConfig task;
};
RolloutReport RunRollouts(const RolloutOptions& options, ReplayRecorder* replay = nullptr);

// The evaluation as one JSON object (the `coopnav-eval --json` contract, also written by
// `coopnav-inspect rollout`): scenario, policy, intervention, episodes, eta, xi,
// terminal_distance, arrival_gap (null if no episode all-arrived), spl, intervention_rate,
// safety (enabled, rate, correction), episode_length, xi_by_type (static/agent/dynamic), overridden_collision_share, gate_weights
// (N x experts, empty without a gate), per_agent (success per agent), ci (95% intervals as
// [lo, hi] of eta, xi, per_agent (one per agent): Wilson; of terminal_distance and spl:
// percentile bootstrap over agent-episodes; of arrival_gap, episode_length and intervention_rate:
// over episodes) and records (one object per episode). docs/training.md lists the keys.
std::string RolloutReportJson(const RolloutReport& report);

// Top view of the scenario with the recorded trajectories of `record`.
std::string RolloutTrajectorySvg(const Scenario& scenario, const RolloutEpisode& episode, const std::string& title);

}  // namespace coopnav
