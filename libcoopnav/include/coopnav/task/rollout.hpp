// Rollouts of a policy over a scenario's pair variants and the metrics of S12 that need no
// learning: eta, xi, mean terminal distance, arrival gap and intervention rate. Behind
// `coopnav-inspect rollout` (apps/rollout_cli.hpp).
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "coopnav/env/config.hpp"
#include "coopnav/task/config.hpp"
#include "coopnav/task/metrics.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/policy.hpp"

namespace coopnav {

class ReplayRecorder;  // task/replay.hpp
class OccupancyGrid;   // env/planning.hpp

// One rollout episode: the shared S12 record (task/metrics.hpp) plus what only rollouts keep.
struct RolloutEpisode {
  EpisodeRecord record;
  std::uint64_t seed = 0;
  double team_return = 0.0;                                // sum over steps of r_t
  std::vector<std::vector<Eigen::Vector3d>> trajectories;  // (N, steps + 1) if recorded
};

// An evaluation of one scenario (or pool): what was flown, the summary of S12 and every episode.
struct RolloutReport {
  std::string scenario;
  std::string policy;
  bool intervention = false;
  bool safety = false;             // the safety filter flew (task.safety.enabled)
  MetricSummary summary;           // every S12 metric with its interval (Summarize of the records)
  std::vector<RolloutEpisode> records;
};

// The end-of-episode fields of `record` from the finished episode's world state: steps,
// arrived, arrival_step, terminal_distance, collisions (per agent) and collisions_by_type.
// Shared by the evaluator and the trainer.
void RecordEpisodeEnd(const WorldState& state, EpisodeRecord* record);
// Adds one step's safety-filter work (StepInfo::safety) to `record`'s safety fields.
void RecordSafetyStep(const StepInfo& info, EpisodeRecord* record);

// The reference paths of SPL and SCT: the A* length (m) from each agent's start to its goal in a
// pair variant of `model` (obstacles inflated by the UAV radius, S5; the grid's cell is
// ReferenceGridCell, env/planning.hpp), 0 where there is no path. Each variant's lengths are
// computed the first time they are asked for and kept (an evaluation flies only some of a large
// scenario's variants); the grid is built on first use. `model` must outlive this object.
class ReferencePaths {
 public:
  ReferencePaths(const WorldModel& model, const SimConfig& sim);
  ~ReferencePaths();
  ReferencePaths(ReferencePaths&&) noexcept;
  ReferencePaths& operator=(ReferencePaths&&) noexcept;
  // (N) metres, for pair variant `variant` of the model.
  const std::vector<double>& Lengths(int variant);

 private:
  const WorldModel* model_;
  double z_, inflate_;
  std::unique_ptr<OccupancyGrid> grid_;
  std::vector<std::vector<double>> lengths_;  // (variants) empty until asked for
  std::vector<char> known_;                   // (variants)
};

// ReferencePaths of every pair variant of `model`: the SPL denominators, (variants, N).
std::vector<std::vector<double>> ShortestPathLengths(const WorldModel& model, const SimConfig& sim);

// One episode's record filled step by step, as RunRollouts keeps every episode (the Python
// package's environments record theirs with it too, so their metrics are coopnav-eval's):
//   env.Reset(...); recorder.Begin(env, seed, lengths[variant]);
//   while (!env.done()) { recorder.Decide(policy.gate_weights()); recorder.Record(env, env.Step(a)); }
//   recorder.Finish(env);
class EpisodeRecorder {
 public:
  // `deadlock`: the deadlock rule of the outcome split (DeadlockMonitor).
  explicit EpisodeRecorder(DeadlockConfig deadlock = {}) : monitor_(deadlock) {}
  // After NavEnv::Reset. `shortest_path` (N) are the episode's A* lengths (empty: unknown, SPL and
  // SCT 0); `trajectories` keeps every position (RolloutEpisode::trajectories).
  void Begin(const NavEnv& env, std::uint64_t seed, std::vector<double> shortest_path, bool trajectories = false);
  // The gate weights (N, experts) of the action about to be stepped; null: the policy has none.
  void Decide(const Eigen::MatrixXd* gate_weights);
  // After every NavEnv::Step: path lengths, the override and filter counts, who flew each
  // agent-step (Flown), the first collision and the deadlock monitor.
  void Record(const NavEnv& env, const StepResult& step);
  // After the last step: the end-of-episode fields (RecordEpisodeEnd), the A* lengths and the
  // SCT reference times (shortest_path / (sim.uav.v_max_xy sim.dt)).
  void Finish(const NavEnv& env);
  const RolloutEpisode& episode() const { return episode_; }
  RolloutEpisode& episode() { return episode_; }

 private:
  RolloutEpisode episode_;
  std::vector<double> shortest_path_;
  std::vector<Eigen::Vector3d> last_;  // (N) positions before the step, for the path length
  std::vector<char> arrived_;          // (N) arrived before the step (Flown::kAtGoal)
  std::vector<double> distance_;       // (N) the deadlock monitor's input, metres to the goal
  bool trajectories_ = false;
  DeadlockMonitor monitor_;
};

// Fills report->summary (Summarize) from report->records.
void SummarizeReport(RolloutReport* report);

// The replay page title of an evaluation (task/replay.hpp):
// "<scenario>, <policy>[ + intervention][ + safety filter], seed <seed>".
std::string ReplayTitle(const RolloutReport& report, std::uint64_t seed);

// What watches the steps of an episode besides its record: a trainer's learner, which stores each
// transition and updates when due (src/train/learners.hpp).
class EpisodeObserver {
 public:
  virtual ~EpisodeObserver() = default;
  // Just before NavEnv::Step, with the observation the action was chosen for.
  virtual void BeforeStep(const NavEnv& /*env*/, const MultiAgentObs& /*obs*/) {}
  // Just after NavEnv::Step.
  virtual void AfterStep(const NavEnv& env, const StepResult& step) = 0;
};

// The order of an evaluation's episodes (the `coopnav-eval --seed SEED` contract): episode e's
// seed is output e + 1 of the SplitMix64 stream started at SEED, and over a pool of S scenarios
// (a single scenario: S = 1) it flies member e mod S on that member's pair variant
// (e / S) mod V_member. RunRollouts flies it; each of the Python environments takes its resets
// from one (docs/python.md, "Seeding").
class EpisodeSchedule {
 public:
  struct Episode {
    std::uint64_t seed = 0;  // what NavEnv::Reset takes
    int member = 0;          // index into the pool
    int variant = 0;         // index into that member's pair variants
  };
  // `variant_counts` (S): each member's number of pair variants, each >= 1.
  EpisodeSchedule(std::uint64_t seed, std::vector<int> variant_counts);
  // The next episode; advances the stream and the round robin.
  Episode Next();
  // Starts over from `seed` at episode 0.
  void Restart(std::uint64_t seed);
  // The round robin goes on as if `episode` episodes had been flown (the seed stream does not
  // move): Next then flies episode `episode`'s member and variant, e.g. variant v of a single
  // scenario after Seek(v).
  void Seek(long episode);
  // Episodes of the round robin so far (Next adds one).
  long episode() const { return episode_; }

 private:
  std::uint64_t stream_;            // SplitMix64 state
  std::vector<int> variant_counts_;  // (S)
  long episode_ = 0;
};

// The first `count` episode seeds of EpisodeSchedule(seed, ...).
std::vector<std::uint64_t> EpisodeSeeds(std::uint64_t seed, int count);

// The one episode runner of the evaluator, `coopnav-inspect rollout` and both trainers: flies
// `policy` in `env` from `first` (what NavEnv::Reset with `seed` returned) until the episode ends, filling `recorder`
// (Begin with `shortest_path` and `trajectories`, a Record per step, Finish). Actions draw from
// `rng`. Per step: the stop check, Policy::ActInWorld, the gate weights, observer->BeforeStep,
// NavEnv::Step, observer->AfterStep, the replay and the record. Returns false, with the record
// unfinished, when *stop was set before a step.
bool RunEpisode(NavEnv* env, const MultiAgentObs& first, Policy* policy, Rng& rng, std::uint64_t seed,
                std::vector<double> shortest_path, bool trajectories, EpisodeRecorder* recorder, EpisodeObserver* observer = nullptr,
                ReplayRecorder* replay = nullptr, const std::atomic<bool>* stop = nullptr);

// Runs `episodes` episodes of `policy` in `env`'s scenario `scenario` in the order of
// EpisodeSchedule(seed, ...): episode e on pair variant e mod (number of variants). The policy
// acts with an Rng of its own per episode (seeded from the episode seed), apart from the world's.
// `record_episode` >= 0 keeps that episode's trajectories; a non-null `replay` records every
// episode step by step for the replay page. The SPL and SCT references (ReferencePaths) are
// computed once per (scenario, variant) flown.
RolloutReport RunRollouts(NavEnv* env, int scenario, Policy* policy, int episodes, std::uint64_t seed,
                          int record_episode = -1, ReplayRecorder* replay = nullptr);
// The same over a pool of scenarios (NavEnv::ScenarioPool): episode e flies member e mod S on
// that member's variant (e / S) mod V, so a pool of one is the call above. `deadlock`: the
// outcome split's deadlock rule.
RolloutReport RunRollouts(NavEnv* env, const std::vector<int>& scenarios, Policy* policy, int episodes,
                          std::uint64_t seed, int record_episode = -1, ReplayRecorder* replay = nullptr,
                          const DeadlockConfig& deadlock = {});

struct RolloutOptions {
  std::string scenario = "maze_01";  // built-in name or path
  std::string policy = "greedy";     // a ScriptedPolicyNames() entry
  bool intervention = true;
  int episodes = 20;
  std::uint64_t seed = 0;
  int record_episode = -1;           // keep this episode's trajectories (for the SVG)
  SimConfig sim;
  TaskConfig task;
  DeadlockConfig deadlock;           // the outcome split's deadlock rule
};
RolloutReport RunRollouts(const RolloutOptions& options, ReplayRecorder* replay = nullptr);

// The evaluation as one JSON object (the `coopnav-eval --json` contract, also written by
// `coopnav-inspect rollout`): scenario, policy, intervention, episodes, eta, xi,
// terminal_distance, arrival_gap (null if no episode all-arrived), spl, intervention_rate,
// safety (enabled, rate, correction), episode_length, xi_by_type (static/agent/dynamic), overridden_collision_share, gate_weights
// (N x experts, empty without a gate), per_agent (success per agent), ci (95% intervals as
// [lo, hi] of eta, xi, per_agent (one per agent): Wilson; of terminal_distance and spl:
// percentile bootstrap over agent-episodes; of arrival_gap, episode_length and intervention_rate:
// over episodes) and records (one object per episode). Ours beyond S12, keys added beside them
// (docs/task.md, "Metrics"): sct, makespan (null as arrival_gap), flown_by (policy, filter,
// override, at_goal), outcomes (arrived, static, agent, dynamic, deadlock, timeout),
// deadlock_rate, each with its interval in ci (sct: over agent-episodes; makespan, flown_by: over
// episodes; outcomes, deadlock_rate: Wilson); per record outcome, makespan, deadlock_step, sct
// (per agent) and flown_by. docs/training.md lists S12's keys, docs/task.md ("Metrics") ours.
std::string RolloutReportJson(const RolloutReport& report);

// Top view of the scenario with the recorded trajectories of `record`.
std::string RolloutTrajectorySvg(const Scenario& scenario, const RolloutEpisode& episode, const std::string& title);

}  // namespace coopnav
