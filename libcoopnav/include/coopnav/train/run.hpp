// One training run from a config, whichever trainer it needs, and the evaluation of a trained or
// scripted team: the pieces `coopnav-train`, `coopnav-eval` and the experiment runner share.
//   TrainFromConfig: dispatches on the config's "algorithm" through the one registry of algorithms
//     (src/train/algorithms.hpp: the MASAC Trainer with the curriculum, or MappoTrainer), applies
//     seed/budget overrides, resumes a run directory of either on request.
//   TrainedTeam: a trained team of either algorithm loaded through the same registry: its actors
//     behind the Policy interface and the configs it was trained with (coopnav-eval, the Python
//     package's Policy).
//   EvalTeam: a policy together with the simulator/task config it was trained with, evaluated by
//     RunRollouts (task/rollout.hpp) with the S12 metrics.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "coopnav/env/config.hpp"
#include "coopnav/task/config.hpp"
#include "coopnav/task/policy.hpp"
#include "coopnav/task/rollout.hpp"
#include "coopnav/train/progress.hpp"

namespace coopnav {

struct TrainRunOptions {
  std::int64_t seed = -1;  // >= 0 overrides the config's seed (ignored on resume)
  int episodes = 0;        // > 0 overrides the episode budget
  bool resume = false;     // continue the newest checkpoint of the run directory (either trainer)
};

// Every scenario a training config (MASAC or MAPPO) names loads now, before a run writes anything
// (issue 21; final_eval was only resolved after the whole run): the training scenarios (the
// curriculum's stages, MAPPO's scenarios; one scenario each), the curriculum's variety pools and
// train.final_eval (a pool's first member is generated), each with as many agents as the first
// training scenario. `algorithm` is TrainConfigAlgorithm's answer for the text; `uav_radius` the
// config's sim.uav.radius (the trainers load with it). Throws naming `source` and the JSON pointer:
//   cfg.json: /train/final_eval/0: scenario 'maze_99' does not load: maze_99: no such file ...
void CheckConfigScenarios(const std::string& json_text, const std::string& source, const std::string& algorithm,
                          double uav_radius);

// Trains into `run_dir` from a config given as text (`source` names it in error messages). With
// options.resume the config is the run directory's own config.json and `config_json` is unused.
// Stops between steps when *stop is set (the trainer checkpoints first).
TrainRunSummary TrainFromConfig(const std::string& config_json, const std::string& source, const std::string& run_dir,
                                const TrainRunOptions& options, const std::atomic<bool>* stop = nullptr,
                                const std::function<void(const TrainProgress&)>& on_progress = {});

// The shipped team's directory (data/policies/builtin): the installed copy, or the one in the
// source tree the library was built from. Throws when neither holds policy.safetensors.
std::string BuiltinPolicyDir();

// A trained team of either algorithm: its learner's actors behind the Policy interface and the
// configs it was trained with.
class TrainedTeam {
 public:
  // `path`: a run directory of either trainer, or a learner/policy .safetensors file with
  // config.json beside it; the algorithm is that config.json's "algorithm" (MASAC without one),
  // chosen by the registry (src/train/algorithms.hpp). `label` names a MASAC team's policies
  // ("masac", "builtin"); a MAPPO team's are "mappo".
  static std::unique_ptr<TrainedTeam> Load(const std::string& path, const std::string& label = "masac");
  virtual ~TrainedTeam() = default;

  // The actors, both over the team's one learner: deterministic, tanh(mu) (what evaluation
  // flies), or sampling (MASAC: from each agent's own stream; MAPPO: from the learner's acting
  // stream; both restored from the file with the weights).
  virtual Policy& policy(bool deterministic) = 0;
  virtual int num_agents() const = 0;
  // "masac" or "mappo".
  const std::string& algorithm() const { return algorithm_; }
  const SimConfig& sim() const { return sim_; }
  // task.obs.history is K, the observations per window the actors read.
  const TaskConfig& task() const { return task_; }
  // The run's eval.intervention (on for the full framework, off for MAPPO and the ablations).
  bool default_intervention() const { return default_intervention_; }

 protected:
  TrainedTeam(std::string algorithm, SimConfig sim, TaskConfig task, bool default_intervention)
      : algorithm_(std::move(algorithm)), sim_(std::move(sim)), task_(std::move(task)),
        default_intervention_(default_intervention) {}

 private:
  std::string algorithm_;
  SimConfig sim_;
  TaskConfig task_;
  bool default_intervention_;
};

// A team to evaluate: a learned policy with the configs it was trained with, or a scripted one.
class EvalTeam {
 public:
  // `path`: a run directory of either trainer, or a learner/policy .safetensors file with
  // config.json beside it. `name` labels MASAC policies ("masac", "builtin").
  static std::unique_ptr<EvalTeam> FromRun(const std::string& path, const std::string& name = "masac");
  // A loaded team (TrainedTeam::Load), evaluated with its deterministic policy and its configs.
  static std::unique_ptr<EvalTeam> FromTeam(std::unique_ptr<TrainedTeam> team);
  // "random" | "greedy" with default simulator and task configs.
  static std::unique_ptr<EvalTeam> Scripted(const std::string& policy, SimConfig sim = {}, TaskConfig task = {});
  ~EvalTeam();

  // "masac", "mappo", "builtin", "random" or "greedy".
  const std::string& name() const { return name_; }
  // Whether the team flies with the local-optima intervention unless told otherwise: the run's
  // evaluation setting (on for the full framework, off for MAPPO and the ablations without it);
  // on for scripted teams (part of the deployed system, S8).
  bool default_intervention() const { return default_intervention_; }
  const SimConfig& sim() const { return sim_; }
  // Replaces the simulator config the team is evaluated in (e.g. an evaluation noise protocol).
  void set_sim(const SimConfig& sim) { sim_ = sim; }
  // Replaces the task config (observation, reward, intervention, safety) it is evaluated with;
  // the observation must stay the one the policy was trained on.
  void set_task(const TaskConfig& task) { task_ = task; }
  const TaskConfig& task() const { return task_; }
  // The learned team (null for a scripted one).
  TrainedTeam* trained() { return trained_.get(); }

  // `episodes` episodes on `scenario` (built-in name or path), pair variants round-robin, with
  // the intervention on or off; `record_episode` >= 0 keeps that episode's trajectories.
  // `safety` switches the safety filter on or off (its other settings are the team's, or the
  // defaults); unset = the team's own task.safety.enabled. A non-null `replay` records every
  // episode for the replay page (task/replay.hpp).
  RolloutReport Evaluate(const std::string& scenario, int episodes, std::uint64_t seed, bool intervention,
                         int record_episode = -1, std::optional<bool> safety = std::nullopt,
                         ReplayRecorder* replay = nullptr);

 private:
  EvalTeam() = default;
  std::string name_;
  bool default_intervention_ = true;
  SimConfig sim_;
  TaskConfig task_;
  std::unique_ptr<TrainedTeam> trained_;  // null for a scripted team
};

}  // namespace coopnav
