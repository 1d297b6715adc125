// What a training run reports, whichever algorithm trains (MASAC: train/trainer.hpp, MAPPO:
// train/mappo_trainer.hpp): one record per training episode (a row of episodes.csv, and what the
// progress callbacks see) and one summary of the run (the "end" event of events.jsonl, what
// TrainFromConfig returns, and an experiment cell's "train" record).
//
// episodes.csv has the shared columns of TrainEpisodeLog in their order, then the algorithm's own
// columns (LearnerColumn), then seconds:
//   episode,stage,scenario,variant,steps,team_return,all_arrived,collisions,intervention_rate,
//   recent_eta,recent_xi,env_steps,updates,<the algorithm's columns>,seconds
// MASAC's columns: critic_loss,actor_loss,bc_loss,alpha (means over the episode's updates),
// beta_coop,replay_size,coop_occupancy,ind_occupancy,safety_rate,safety_correction. MAPPO's:
// critic_loss,actor_loss (its value and surrogate losses),entropy,approx_kl,clip_fraction,
// explained_variance (of the most recent update),log_std.
#pragma once

#include <string>
#include <vector>

namespace coopnav {

// The counters of a run, as they stand (a resumed run continues them).
struct TrainCounters {
  int episode = 0;      // counted training episodes
  long env_steps = 0;   // steps of counted training episodes
  long updates = 0;     // learner updates
  int evaluations = 0;  // evaluation rounds (their seeds count them)
};

// One of the columns of episodes.csv that only one algorithm logs.
struct LearnerColumn {
  const char* name = "";  // the CSV header's name
  bool integer = false;   // a count, written as a whole number
  double value = 0.0;
};

// One training episode, as logged.
struct TrainEpisodeLog {
  int episode = 0;           // 1-based, counted over the whole run (a resumed run continues the count)
  std::string stage;         // MASAC: the curriculum stage being learned; MAPPO: the scenario flown
  std::string scenario;      // the scenario this episode flew (MASAC: a mastered one under p_hist)
  std::string variant;       // its pair variant
  int steps = 0;
  double team_return = 0.0;  // sum of r_t (unscaled)
  bool all_arrived = false;
  int collisions = 0;        // summed over agents
  double intervention_rate = 0.0;  // overridden agent-steps / agent-steps
  double recent_eta = 0.0;   // over the last train.log_window training episodes
  double recent_xi = 0.0;
  long env_steps = 0;        // training env steps so far
  long updates = 0;          // learner updates so far
  std::vector<LearnerColumn> learner;  // the algorithm's own columns, in episodes.csv order
  double seconds = 0.0;      // wall-clock since this process started training (or resuming)

  // The value of the algorithm's column `name`; throws coopnav::Error naming the columns there are.
  double Column(const std::string& name) const;
};

// What the progress callback of TrainFromConfig sees after each training episode.
struct TrainProgress {
  TrainEpisodeLog log;
  int budget = 0;            // the episode budget
  int first_episode = 0;     // episodes already done when this process started (resume)
  long first_env_steps = 0;  // env steps already done when this process started
};

// A whole run, as it ended.
struct TrainRunSummary {
  std::string algorithm;  // "masac" | "mappo"
  int episodes = 0;
  long env_steps = 0;
  long updates = 0;
  bool interrupted = false;  // a stop request ended it before its budget
  double seconds = 0.0;
  // The curriculum's outcome, for an algorithm with one (MASAC; false and empty for MAPPO).
  bool curriculum = false;
  bool finished_curriculum = false;
  std::vector<std::string> mastered;
};

}  // namespace coopnav
