// The training procedure of the paper's Algorithm 1 (SPEC S10-S11), end to end:
//   warm-up with uniform actions; the intervention override (inside NavEnv); replay tagging with
//   scenario and pair ids; end-of-episode demo-buffer routing; history mixing p_hist; an
//   evaluation of the current stage every T_eval episodes under the dual condition;
//   retrospective evaluation with reinstatement; K_prefill episodes per mastered stage; a startup
//   evaluation when resuming; updates_per_interval gradient steps every T_update env steps.
//
// A run directory holds: config.json (resolved), episodes.csv (one row per training episode),
// events.jsonl (evaluations, stage passes, prefills, checkpoints), checkpoint-<episode>/ with
// learner.safetensors (networks, Adam moments, per-agent RNG streams), buffers.safetensors
// (replay and demo buffers) and state.json (counters, curriculum, RNG states, checksums),
// LATEST naming the newest complete checkpoint, and policy.safetensors (the final actors).
// With train.trace_params, param_trace.csv holds ParameterHash() after every update. On resume,
// both logs drop the rows written after the checkpoint, so a resumed run's logs equal an
// uninterrupted run's.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "coopnav/train/config.hpp"
#include "coopnav/train/progress.hpp"
#include "coopnav/task/metrics.hpp"

namespace coopnav {

class MasacLearner;
namespace detail {
struct EpisodePick;
}

// Wall-clock seconds of a trainer's work by kind, summed since it was built (coopnav-bench train
// reports their shares). Only the calls named are timed; the rest of a run (replay and demo
// storage, logs, checkpoints) is what remains of the total.
struct TrainTiming {
  double env = 0.0;         // NavEnv::Reset and Step of training and prefill episodes
  double acting = 0.0;      // the policy's actions in those episodes (batch-1 inference)
  double update = 0.0;      // MasacLearner::Update
  double sampling = 0.0;    // replay and demo minibatches for the updates
  double evaluation = 0.0;  // curriculum evaluations, env and policy together
};

class Trainer {
 public:
  // Creates (or reuses) `run_dir` and writes config.json. Builds the learner, buffers and envs.
  Trainer(const TrainConfig& config, std::string run_dir);
  ~Trainer();

  // Loads the newest checkpoint of the run directory and runs the startup evaluation.
  // Throws if there is none or it does not match the config.
  void Resume();

  // Trains until every stage is mastered, `max_episodes` training episodes have run in total
  // (<= 0: the config's budget) or *stop is set (checked between steps). Writes a checkpoint and
  // the final policy before returning.
  TrainRunSummary Run(int max_episodes = 0, const std::atomic<bool>* stop = nullptr,
                      const std::function<void(const TrainEpisodeLog&)>& on_episode = {});

  // Writes checkpoint-<episode>/ and then LATEST (atomically), and removes older checkpoints.
  void SaveCheckpoint();

  // Evaluates the current policy (deterministic, evaluation intervention setting) on a scenario.
  MetricSummary Evaluate(const std::string& scenario, int episodes, std::uint64_t seed);

  const TrainConfig& config() const { return config_; }
  const std::string& run_dir() const { return run_dir_; }
  const TrainCounters& counters() const;
  const Curriculum& curriculum() const { return curriculum_; }
  MasacLearner& learner();
  const TrainTiming& timing() const;
  // FNV-1a over every learner tensor (StateTensors: actors, critics, target, log-alphas, Adam
  // moments and steps, per-agent RNG streams), for determinism checks.
  std::uint64_t ParameterHash() const;

 private:
  struct Impl;
  // The curriculum's pick of the next episode (stage, or a variety scenario).
  detail::EpisodePick PickEpisode();
  // curriculum.variety: the train_env scenario of this episode's variety draw, or -1.
  int VarietyScenario();
  StageEvaluation EvaluateStage(int stage);
  void Prefill(const std::vector<int>& stages, const std::atomic<bool>* stop);
  void HandleEvaluation(const std::atomic<bool>* stop);
  void ApplyLearningRateSchedule();  // curriculum.lr_decay after passes_ passed evaluations

  TrainConfig config_;
  std::string run_dir_;
  Curriculum curriculum_;
  std::unique_ptr<Impl> impl_;
  int passes_ = 0;  // passed evaluations so far (curriculum.lr_decay counts them)
};

// Loads a trained team for evaluation: `path` is a run directory (config.json +
// policy.safetensors, or its newest checkpoint) or a learner/policy .safetensors file with a
// config.json beside it.
std::unique_ptr<MasacLearner> LoadTrainedLearner(const std::string& path, TrainConfig* config_out = nullptr);

}  // namespace coopnav
