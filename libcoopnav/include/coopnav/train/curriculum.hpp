// The safety-aware dual-condition curriculum (paper Algorithm 1, SPEC S11), as a pure state
// machine: it decides, the trainer acts. Evaluations are supplied by the caller (a callback), so
// the logic is tested with scripted results.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "coopnav/core/rng.hpp"

namespace coopnav {

struct CurriculumConfig {
  std::vector<std::string> stages = {"maze_01", "maze_02", "maze_03", "maze_04", "maze_05", "maze_06", "maze_07"};
  int eval_interval = 100;        // T_eval, episodes between evaluations of the current stage
  int eval_episodes = 20;         // episodes per evaluation (pair variants round-robin)
  double p_hist = 0.40;           // probability that a training episode replays a mastered stage
  int prefill_episodes = 15;      // K_prefill, episodes per mastered stage after each advance
  bool safety_condition = true;   // require xi <= tau_xi as well as eta >= tau_eta
  bool retrospective = true;      // re-evaluate mastered stages after each advance
  // Where a stage that fails its retrospective evaluation goes back into the queue. SPEC S11
  // says only "back into the queue"; Algorithm 1 advances the stage after every pass.
  //   kInOrder: at its curriculum position, ahead of every queued stage that comes after it in
  //             the curriculum (so usually it is trained again at once). The default.
  //   kEnd:     after every stage still queued, so training advances first (Algorithm 1's
  //             "advance stage" read literally) and the reinstated stages are won back at the end.
  enum class Reinstate { kInOrder, kEnd };
  Reinstate reinstate = Reinstate::kInOrder;
  // Learning-rate schedule (ours; the paper keeps its rates constant): after the k-th passed
  // evaluation every learning rate is the configured one times max(lr_min_scale, lr_decay^k).
  // 1 = constant. A policy that keeps changing at the rate that learned maze_01 fast loses
  // passed stages between evaluations (notebook/notebook.md, "Full curriculum").
  double lr_decay = 1.0;
  double lr_min_scale = 0.1;
  // Training variety (ours, not the paper's; docs/training.md, "Training variety"): with
  // probability variety_share a training episode flies a scenario drawn uniformly from the
  // members of the `variety` pools (ExpandScenarioPool, e.g. "generated:local_optima:1-200")
  // whose type is the type of a stage already reached (mastered or current), instead of the
  // stage NextEpisodeStage chose. The curriculum never evaluates them. Empty or 0 = off, and then
  // no random draw is made (runs without it are unchanged).
  std::vector<std::string> variety = {};
  double variety_share = 0.0;
};

struct StageThresholds {
  double tau_eta = 0.80;  // minimum cooperative success rate
  double tau_xi = 0.20;   // maximum collision rate
};

struct StageEvaluation {
  double eta = 0.0;  // all agents arrived, fraction of episodes
  double xi = 0.0;   // any collision, fraction of episodes
};

// What happened at one evaluation point.
struct CurriculumEvent {
  int stage = -1;                          // the stage that was evaluated
  StageEvaluation result;
  bool passed = false;                     // dual condition met
  std::vector<int> retrospective;          // mastered stages re-evaluated (in order)
  std::vector<StageEvaluation> retrospective_results;
  std::vector<int> reinstated;             // mastered stages that failed and went back in the queue
  std::vector<int> prefill;                // stages to collect prefill_episodes each into the replay buffer
  int next_stage = -1;                     // current stage afterwards (-1: all mastered)
};

class Curriculum {
 public:
  using Evaluate = std::function<StageEvaluation(int stage)>;

  Curriculum(CurriculumConfig config, std::vector<StageThresholds> thresholds);

  const CurriculumConfig& config() const { return config_; }
  int num_stages() const { return static_cast<int>(config_.stages.size()); }
  // The stage being learned, or -1 once every stage is mastered.
  int current_stage() const { return queue_.empty() ? -1 : queue_.front(); }
  bool finished() const { return queue_.empty(); }
  const std::vector<int>& mastered() const { return mastered_; }
  const std::vector<int>& queue() const { return queue_; }

  // The dual condition: eta >= tau_eta and (if the safety condition is on) xi <= tau_xi.
  bool Passes(int stage, const StageEvaluation& e) const;

  // The stage of the next training episode: with probability p_hist a mastered stage (uniform),
  // otherwise the current stage. Consumes draws from `rng` only when mastered stages exist.
  int NextEpisodeStage(Rng& rng) const;

  // Called every eval_interval episodes with the evaluation of the current stage. On a pass:
  // the stage is mastered, the previously mastered stages are re-evaluated through `evaluate`
  // (failures are reinstated into the queue as config().reinstate says), every stage still mastered is
  // listed for prefill, and the queue advances.
  CurriculumEvent OnEvaluation(const StageEvaluation& current, const Evaluate& evaluate);

  // Startup check when training resumes from a checkpoint: re-evaluates the mastered stages,
  // reinstates failures, and lists the rest for prefill.
  CurriculumEvent StartupEvaluation(const Evaluate& evaluate);

  // Restores a saved state (checkpoints); throws if the indices are inconsistent.
  void Restore(const std::vector<int>& mastered, const std::vector<int>& queue);

 private:
  // Evaluates every mastered stage into event->retrospective*, listing failures as reinstated.
  void Recheck(const Evaluate& evaluate, CurriculumEvent* event) const;
  void Reinstate(int stage);

  CurriculumConfig config_;
  std::vector<StageThresholds> thresholds_;
  std::vector<int> mastered_;  // in the order they were mastered
  std::vector<int> queue_;     // stages still to learn, front = current (see Reinstate)
};

}  // namespace coopnav
