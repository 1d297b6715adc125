// The one training loop of both trainers (MASAC: train/trainer.cpp, MAPPO: train/mappo_trainer.cpp),
// after RLtools' loop: a short core step (pick an episode, fly it through the episode runner of
// task/rollout.hpp with the learner watching every step, count it, let the learner update when
// due) and the side jobs composed around it as steps run after every counted episode (the
// episode log and progress, evaluation and curriculum, checkpoints). The algorithms plug in
// through TrainLearner (train/learner.hpp; its MASAC and MAPPO adapters: train/learners.hpp).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "coopnav/core/rng.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/rollout.hpp"
#include "coopnav/train/progress.hpp"
#include "coopnav/train/trainer.hpp"
#include "core/json.hpp"
#include "train/learner.hpp"
#include "train/run_directory.hpp"

namespace coopnav::detail {

// Adds the wall-clock seconds of f() to *seconds and returns what f returns (the timers of
// TrainTiming, which coopnav-bench train reports).
template <typename F>
decltype(auto) Timed(double* seconds, F&& f) {
  struct Clock {
    double* out;
    std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
    ~Clock() { *out += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); }
  } clock{seconds};
  return f();
}

class TrainLoop {
 public:
  // A side job after every counted training episode, in the order added.
  using Step = std::function<void(const RolloutEpisode& episode)>;

  // Training episodes fly with `sim` capped at `max_episode_steps` (0: the scenario's horizon)
  // and, with `terminate_on_collision`, ending at a collision; evaluations with `sim` as it is
  // and the intervention as `eval_intervention` says.
  TrainLoop(const SimConfig& sim, const TaskConfig& task, int max_episode_steps, bool terminate_on_collision,
            bool eval_intervention, std::string run_dir, int log_window);

  void set_learner(TrainLearner* learner) { learner_ = learner; }

  // Flies training episodes until `budget` are counted or `finished()`: the core step, with the
  // side jobs `steps` after each counted episode. `pick` chooses each episode (drawing from
  // episode_rng); a stop cuts the episode flying off at its next step (a `finished` that reads
  // the stop ends the loop before the next pick instead, as MASAC's does). Returns whether an
  // episode was cut off.
  bool Run(int budget, const std::atomic<bool>* stop, const std::function<bool()>& finished,
           const std::function<EpisodePick()>& pick, const std::vector<Step>& steps);
  // One episode of train-env scenario `scenario` (variant and seed from episode_rng) through
  // the episode runner; false when a stop cut it off.
  bool FlyEpisode(int scenario, int tag, bool training, const std::atomic<bool>* stop);
  const RolloutEpisode& last_episode() const { return recorder_.episode(); }

  // `policy` on eval-env `scenario` (a pool: ScenarioPool), timed as evaluation.
  MetricSummary Evaluate(Policy* policy, const std::string& scenario, int episodes, std::uint64_t seed);
  // train.final_eval: one "final_evaluation" event per scenario.
  void FinalEvaluations(Policy* policy, const std::vector<std::string>& names, int episodes, std::uint64_t seed);

  // The run directory with config.json and the episodes.csv header (for the learner's columns).
  void CreateRun(const std::string& config_json) const;
  // On resume, after RestoreCheckpoint: the logs cut back to what checkpoint `dir` has seen.
  void TrimLogs(const std::string& dir) const;
  // The log of the counted training episode `episode` (the recent eta and xi over the last
  // log_window counted episodes, the learner's columns), appended to episodes.csv.
  TrainEpisodeLog LogEpisode(const RolloutEpisode& episode, std::string stage);
  // The run's counters as they stand, and the "end" event that reports them.
  TrainRunSummary Summary(std::string algorithm, bool interrupted) const;
  void LogEnd(const TrainRunSummary& summary) const { LogEvent(EndEventJson(summary)); }
  double seconds() const;
  void LogEvent(const Json& event) const { run_.AppendEvent(event.dump()); }

  // checkpoint-<episode>/ with the learner's files and `extra` fields beside the loop's, then a
  // "checkpoint" event.
  void SaveCheckpoint(const Json& extra);
  // The newest checkpoint: learner, counters, episode stream, recent outcomes. Returns its
  // directory and state (for the algorithm's own fields); the logs are not trimmed yet.
  // `ranged`: the counters are checked against their ranges.
  std::pair<std::string, Json> RestoreCheckpoint(bool ranged);
  int checkpoint_episode() const { return checkpoint_episode_; }

  NavEnv& train_env() { return train_env_; }
  NavEnv& eval_env() { return eval_env_; }
  const RunDirectory& run() const { return run_; }
  TrainCounters counters;  // kept by the loop, advanced by the learner (updates) and the steps
  Rng episode_rng{0};  // scenario, variant and seed of each episode
  TrainTiming timing;

 private:
  NavEnv train_env_;
  NavEnv eval_env_;
  RunDirectory run_;
  int log_window_;
  TrainLearner* learner_ = nullptr;
  EpisodeRecorder recorder_;
  // Times NavEnv::Step for TrainTiming::env and hands every step on to the learner.
  struct StepTimer : EpisodeObserver {
    TrainLoop* loop = nullptr;
    bool training = false;
    std::chrono::steady_clock::time_point t0;
    void BeforeStep(const NavEnv& env, const MultiAgentObs& obs) override;
    void AfterStep(const NavEnv& env, const StepResult& step) override;
  } observer_;
  void PushRecent(const EpisodeRecord& record, double* eta, double* xi);
  std::deque<std::pair<bool, bool>> recent_;  // (all arrived, any collision) of recent episodes
  int checkpoint_episode_ = -1;               // the episode of the newest checkpoint written or resumed
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace coopnav::detail
