// The on-policy training loop of the MAPPO baseline (rl/mappo.hpp) over NavEnv: the same
// environment, episodes (pair variants, horizon, rewards) and evaluation (RunRollouts, S12
// metrics) as the full framework, without curriculum, demo buffers or behaviour cloning, and
// with the execution-level intervention OFF by default (it is not part of that baseline).
//
// Per training episode the scenario is drawn uniformly from `scenarios`, the pair variant
// uniformly from its variants; every `rl.rollout_episodes` finished episodes one PPO update runs
// on them and the rollout is cleared. Every `eval.interval` episodes each training scenario is
// evaluated (`eval.episodes` episodes, deterministic tanh(mu)); the run ends after `episodes`
// training episodes with a zero-shot evaluation of `train.final_eval`.
//
// Config file (data/configs/mappo.json):
//   {"algorithm": "mappo", "seed": 1, "episodes": 2000, "scenarios": ["maze_01"],
//    "sim": {...}, "obs": {...}, "reward": {...}, "intervention": {...}, "rl": {MappoConfig},
//    "eval": {"interval", "episodes", "intervention", "deterministic"},
//    "train": {"log_window", "max_episode_steps", "max_nonfinite_updates", "final_eval"}}
// Run directory: config.json (resolved), episodes.csv (one row per training episode),
// events.jsonl (evaluations, updates with non-finite losses, checkpoints, resume, final
// evaluations, end), policy.safetensors (the MappoLearner state, rewritten at every evaluation
// and at the end), and the MASAC trainer's checkpoint layout (train/checkpoint.hpp):
// checkpoint-<episode>/ with learner.safetensors (MappoLearner::StateTensors: networks, Adam
// moments, RNG streams, value-normalisation statistics), rollout.safetensors (the episodes
// collected since the last update) and state.json (counters, episode RNG, recent outcomes, the
// latest update's statistics, checksums), and LATEST. Resume() continues from LATEST; a run of
// 2n episodes equals n + Resume() + n bit for bit (one thread, the same config).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "coopnav/env/config.hpp"
#include "coopnav/rl/mappo.hpp"
#include "coopnav/task/config.hpp"
#include "coopnav/task/metrics.hpp"
#include "coopnav/train/learned_policy.hpp"  // MappoPolicy

namespace coopnav {

struct RolloutEpisode;

struct MappoEvalConfig {
  int interval = 50;          // training episodes between evaluations
  int episodes = 20;          // per scenario and evaluation (pair variants round-robin)
  bool intervention = false;  // MAPPO is evaluated as trained: without the intervention
  bool deterministic = true;  // tanh(mu)
};

struct MappoLoopConfig {
  int log_window = 20;                       // episodes in the "recent eta/xi" of the log
  int max_episode_steps = 0;                 // training episodes only, as TrainLoopConfig's
  int max_nonfinite_updates = 5;             // consecutive updates with a non-finite loss before stopping
  std::vector<std::string> final_eval = {};  // scenarios evaluated zero-shot at the end
  int checkpoint_interval = 50;              // episodes between checkpoints (also one at the end of Run)
};

// TaskConfig with the intervention switched off, MAPPO's default.
TaskConfig MappoDefaultTaskConfig();

struct MappoTrainConfig {
  std::uint64_t seed = 1;
  int episodes = 2000;  // training episode budget (evaluation episodes not counted)
  std::vector<std::string> scenarios = {"maze_01"};
  SimConfig sim;
  TaskConfig task = MappoDefaultTaskConfig();
  MappoConfig rl;
  MappoEvalConfig eval;
  MappoLoopConfig train;
};

MappoTrainConfig ParseMappoTrainConfig(const std::string& json_text, const std::string& source);
MappoTrainConfig LoadMappoTrainConfig(const std::string& path);
// The resolved config (every field, with "algorithm": "mappo"); ParseMappoTrainConfig reads it back.
std::string MappoTrainConfigToJson(const MappoTrainConfig& config);

// The "algorithm" of a training config: "mappo" if the file says so, "masac" if the key is
// absent (every MASAC config); throws on any other value. For the CLIs' dispatch.
std::string TrainConfigAlgorithm(const std::string& json_text, const std::string& source);

// One training episode, as logged (episodes.csv).
struct MappoEpisodeLog {
  int episode = 0;  // 1-based
  std::string scenario;
  std::string variant;
  int steps = 0;
  double team_return = 0.0;  // sum of r_t (unscaled)
  bool all_arrived = false;
  int collisions = 0;
  double intervention_rate = 0.0;
  double recent_eta = 0.0;  // over the last log_window training episodes
  double recent_xi = 0.0;
  long env_steps = 0;
  long updates = 0;
  MappoUpdateStats last_update;  // of the most recent update (zeros before the first)
  double log_std = 0.0;          // mean log sigma over actors and action dimensions
  double seconds = 0.0;
};

struct MappoTrainSummary {
  int episodes = 0;
  long env_steps = 0;
  long updates = 0;
  bool interrupted = false;
  double seconds = 0.0;
};

class MappoTrainer {
 public:
  // Creates `run_dir`, writes config.json and (if absent, as the MASAC trainer) the episodes.csv
  // header; builds learner and envs.
  MappoTrainer(const MappoTrainConfig& config, std::string run_dir);
  ~MappoTrainer();

  // Continues from the checkpoint LATEST names: learner, rollout, counters and RNG states; drops
  // the episodes.csv rows and events.jsonl lines logged after it. Throws naming the file when the
  // checkpoint is missing, corrupt (checksums) or does not fit this config.
  void Resume();
  // Writes a checkpoint of the current state (Run does, every train.checkpoint_interval episodes
  // and before it returns). An episode cut off by a stop is not in it.
  void SaveCheckpoint();

  // Trains until `max_episodes` training episodes (<= 0: the config's budget) or *stop is set
  // (checked between steps). Writes a checkpoint and policy.safetensors before returning.
  MappoTrainSummary Run(int max_episodes = 0, const std::atomic<bool>* stop = nullptr,
                        const std::function<void(const MappoEpisodeLog&)>& on_episode = {});

  // The current policy (eval.deterministic, eval.intervention) on a scenario.
  MetricSummary Evaluate(const std::string& scenario, int episodes, std::uint64_t seed);

  const MappoTrainConfig& config() const { return config_; }
  const std::string& run_dir() const { return run_dir_; }
  int episode() const;
  long env_steps() const;
  long updates() const;
  MappoLearner& learner();

 private:
  struct Impl;
  // The episodes.csv row of a training episode, then the progress callback.
  void LogEpisode(const RolloutEpisode& episode, const std::function<void(const MappoEpisodeLog&)>& on_episode);
  // Every eval.interval episodes: each training scenario evaluated, then policy.safetensors.
  void EvaluateScenarios();

  MappoTrainConfig config_;
  std::string run_dir_;
  std::unique_ptr<Impl> impl_;
};

// Loads a trained MAPPO team: `path` is a run directory (config.json + policy.safetensors) or a
// policy .safetensors file with a config.json beside it.
std::unique_ptr<MappoLearner> LoadMappoRun(const std::string& path, MappoTrainConfig* config_out = nullptr);

}  // namespace coopnav
