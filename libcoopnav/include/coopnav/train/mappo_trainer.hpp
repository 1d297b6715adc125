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
//    "train": {"log_window", "max_episode_steps", "max_nonfinite_updates", "final_eval",
//              "checkpoint_interval"}}  (LoopConfig, train/config.hpp)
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
#include "coopnav/train/config.hpp"
#include "coopnav/train/progress.hpp"
#include "coopnav/train/learned_policy.hpp"  // MappoPolicy

namespace coopnav {

struct MappoEvalConfig {
  int interval = 50;          // training episodes between evaluations
  int episodes = 20;          // per scenario and evaluation (pair variants round-robin)
  bool intervention = false;  // MAPPO is evaluated as trained: without the intervention
  bool deterministic = true;  // tanh(mu)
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
  LoopConfig train;  // the loop settings both algorithms have
};

MappoTrainConfig ParseMappoTrainConfig(const std::string& json_text, const std::string& source);
MappoTrainConfig LoadMappoTrainConfig(const std::string& path);
// The resolved config (every field, with "algorithm": "mappo"); ParseMappoTrainConfig reads it back.
std::string MappoTrainConfigToJson(const MappoTrainConfig& config);

// The "algorithm" of a training config: "mappo" if the file says so, "masac" if the key is
// absent (every MASAC config); throws on any other value. For the CLIs' dispatch.
std::string TrainConfigAlgorithm(const std::string& json_text, const std::string& source);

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
  TrainRunSummary Run(int max_episodes = 0, const std::atomic<bool>* stop = nullptr,
                      const std::function<void(const TrainEpisodeLog&)>& on_episode = {});

  // The current policy (eval.deterministic, eval.intervention) on a scenario.
  MetricSummary Evaluate(const std::string& scenario, int episodes, std::uint64_t seed);

  const MappoTrainConfig& config() const { return config_; }
  const std::string& run_dir() const { return run_dir_; }
  const TrainCounters& counters() const;
  MappoLearner& learner();

 private:
  struct Impl;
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
