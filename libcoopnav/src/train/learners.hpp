// The MASAC and MAPPO learners behind the training loop's learner interface (train/loop.hpp),
// adapters over rl/ (which knows nothing of train/): MasacAdapter in masac_adapter.cpp,
// MappoAdapter in mappo_adapter.cpp.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "coopnav/rl/demo_buffer.hpp"
#include "coopnav/rl/mappo.hpp"
#include "coopnav/rl/masac.hpp"
#include "coopnav/rl/replay_buffer.hpp"
#include "coopnav/train/learned_policy.hpp"
#include "coopnav/train/mappo_trainer.hpp"
#include "train/loop.hpp"

namespace coopnav::detail {

// train.trace_params: param_trace.csv, one "update,ParameterHash" row after every update.
inline constexpr const char* kParamTraceHeader = "update,learner_fnv1a";

// MASAC (Algorithm 1): uniform warm-up actions (a RandomPolicy on the warm-up stream) for the
// first rl.warmup_steps training steps, then the sampled actors; every transition into the
// replay buffer, every finished episode into the demo buffers (tagged with the stage being
// learned); rl.updates_per_interval updates every rl.update_interval training steps.
class MasacAdapter final : public TrainLearner {
 public:
  // `learner_rng` seeds the learner; `current_stage` names the stage being learned (demo routing).
  MasacAdapter(const TrainConfig& config, int num_agents, Rng& learner_rng, TrainLoop* loop,
               std::function<int()> current_stage);

  Policy& acting() override { return acting_; }
  Rng& acting_rng() override { return warmup_rng; }
  void BeginEpisode(int tag, int variant, int horizon, bool training) override;
  void BeforeStep(const NavEnv& env, const MultiAgentObs& obs) override;
  void AfterStep(const NavEnv& env, const StepResult& step) override;
  void UpdateWhenDue(bool episode_end) override;
  void EndEpisode(const NavEnv& env, const EpisodeRecord& record) override;
  // The means of the episode's finite updates (0 if none), the BC weight, the buffers' sizes and
  // the safety filter's rate and mean correction.
  std::vector<LearnerColumn> LogColumns(const EpisodeRecord& record) override;
  void Save(const std::string& path) override { learner.Save(path); }
  void AddCheckpoint(std::vector<std::pair<std::string, std::string>>* files, Json* state) override;
  void RestoreCheckpoint(const std::string& dir, const JsonView& state) override;

  // FNV-1a over every learner tensor (Trainer::ParameterHash).
  std::uint64_t ParameterHash() const;

  MasacLearner learner;
  ReplayBuffer replay;
  DemoBuffers demos;
  Rng warmup_rng{0};  // uniform warm-up actions
  Rng sample_rng{0};  // replay and demo minibatches

 private:
  // Warm-up: the rl.warmup_policy (RandomPolicy, or the planner follower) while training env
  // steps < rl.warmup_steps; then the learned actors.
  class Acting final : public Policy {
   public:
    explicit Acting(MasacAdapter* owner);
    std::string name() const override { return learned_.name(); }
    void Reset(int num_agents) override { warmup_->Reset(num_agents); }
    void Act(const MultiAgentObs& obs, Rng& rng, Eigen::MatrixX3d* actions) override;
    void ActInWorld(const WorldModel& model, const WorldState& state, const MultiAgentObs& obs, Rng& rng,
                    Eigen::MatrixX3d* actions) override;

   private:
    bool WarmingUp() const;
    MasacAdapter* owner_;
    std::unique_ptr<Policy> warmup_;
    LearnedPolicy learned_;
  };
  void AppendParamTrace() const;
  // The sums of this episode's finite updates' losses and alpha.
  struct EpisodeStats {
    int updates = 0;
    double critic_loss = 0.0, actor_loss = 0.0, bc_loss = 0.0, alpha = 0.0;
  };

  const TrainConfig& config_;
  TrainLoop* loop_;
  std::function<int()> current_stage_;
  Acting acting_;
  bool training_ = false;
  int t_ = 0;  // steps flown in this episode
  EpisodeTrajectory trajectory_;
  EpisodeStats sums_;
  int nonfinite_in_a_row_ = 0;
  RlMatrix obs_now_, obs_next_, stored_;
  ReplayBatch batch_;
  BcBatch bc_;
};

// MAPPO: the sampled actors act; every step (with its raw action, log-density and who was still
// flying) into the rollout buffer; one PPO update every rl.rollout_episodes counted episodes.
class MappoAdapter final : public TrainLearner {
 public:
  MappoAdapter(const MappoTrainConfig& config, int num_agents, Rng& learner_rng, TrainLoop* loop);

  Policy& acting() override { return acting_; }
  Rng& acting_rng() override { return unused_rng_; }
  void BeginEpisode(int /*tag*/, int /*variant*/, int /*horizon*/, bool /*training*/) override {}
  void BeforeStep(const NavEnv& env, const MultiAgentObs& obs) override;
  void AfterStep(const NavEnv& env, const StepResult& step) override;
  void UpdateWhenDue(bool episode_end) override;
  void EndEpisode(const NavEnv& /*env*/, const EpisodeRecord& /*record*/) override {}
  // The most recent update's losses and diagnostics, and the mean log sigma over actors and action
  // dimensions.
  std::vector<LearnerColumn> LogColumns(const EpisodeRecord& record) override;
  void Save(const std::string& path) override { learner.Save(path); }
  void AddCheckpoint(std::vector<std::pair<std::string, std::string>>* files, Json* state) override;
  void RestoreCheckpoint(const std::string& dir, const JsonView& state) override;

  MappoLearner learner;
  MappoRolloutBuffer buffer;
  MappoUpdateStats last;  // of the most recent update

 private:
  // The sampled actors, keeping the raw action and log-density for the rollout.
  class Acting final : public Policy {
   public:
    explicit Acting(MappoAdapter* owner) : owner_(owner) {}
    std::string name() const override { return "mappo"; }
    void Act(const MultiAgentObs& obs, Rng& rng, Eigen::MatrixX3d* actions) override;

   private:
    MappoAdapter* owner_;
  };

  const MappoTrainConfig& config_;
  TrainLoop* loop_;
  Acting acting_;
  Rng unused_rng_{0};  // the actors draw from the learner's own acting stream
  int episodes_in_buffer_ = 0;
  int nonfinite_ = 0;  // refused updates in a row
  RlMatrix obs_now_, obs_next_, action_, raw_, log_prob_;
  std::vector<char> active_;
};

}  // namespace coopnav::detail
