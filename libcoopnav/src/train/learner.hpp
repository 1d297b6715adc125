// The learner interface of the one training loop (train/loop.hpp): what an algorithm brings
// (acting, observing each step, updates when due, its policy file and checkpoint state). Its
// MASAC and MAPPO adapters: train/learners.hpp. docs/training.md, "The loop".
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "coopnav/core/rng.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/rollout.hpp"
#include "coopnav/train/progress.hpp"
#include "core/json.hpp"

namespace coopnav::detail {

// What an algorithm brings to the loop: acting for a team's observation, observing each step's
// transition (EpisodeObserver::BeforeStep / AfterStep), the end of an episode, an update when
// due, and its policy file and checkpoint state.
class TrainLearner : public EpisodeObserver {
 public:
  // The policy of training episodes (MASAC: the warm-up RandomPolicy, then the sampled actors).
  virtual Policy& acting() = 0;
  // The stream acting() draws from.
  virtual Rng& acting_rng() = 0;
  // Before an episode of `horizon` steps at most on pair variant `variant`; `tag` labels its
  // stored steps (the curriculum stage); `training`: a counted episode (false: a prefill).
  virtual void BeginEpisode(int tag, int variant, int horizon, bool training) = 0;
  // After every step of a training episode (episode_end false, env_steps counted) and after
  // every counted training episode (true): one update or more, if due.
  virtual void UpdateWhenDue(bool episode_end) = 0;
  // After an episode flown to its end (not one a stop cut off).
  virtual void EndEpisode(const NavEnv& env, const EpisodeRecord& record) = 0;
  // Its own columns of episodes.csv after a counted training episode with `record`, in the
  // file's order (the header takes the names of a call with an empty record).
  virtual std::vector<LearnerColumn> LogColumns(const EpisodeRecord& record) = 0;
  // The policy file (policy.safetensors).
  virtual void Save(const std::string& path) = 0;
  // The checkpoint: its files (name, bytes) and the learner's fields of state.json, and back.
  virtual void AddCheckpoint(std::vector<std::pair<std::string, std::string>>* files, Json* state) = 0;
  virtual void RestoreCheckpoint(const std::string& dir, const JsonView& state) = 0;
};

// What the loop asks the algorithm before each training episode: the train-env scenario and its tag.
struct EpisodePick {
  int scenario = 0;
  int tag = 0;
};

}  // namespace coopnav::detail
