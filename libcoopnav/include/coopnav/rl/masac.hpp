// The MASAC learner (SPEC S10, paper "Training Procedure"): one squashed-Gaussian MoE actor,
// Adam optimiser, learned temperature and RNG stream per agent; one centralised twin-Q critic
// with a Polyak target copy.
//
// One update, on a replay minibatch (and a behaviour-cloning batch when BC is on):
//   1. next actions from the CURRENT actors: a'_i = tanh(mu_i(o'_i) + sigma_i eps'_i), log pi'_i
//   2. y = r + gamma (1 - done) (min_j Q'_j(s', a') - sum_i alpha_i log pi'_i)
//      critic loss = mean (Q_1(s, a) - y)^2 + mean (Q_2(s, a) - y)^2; Adam step
//   3. per agent i (in parallel when threads > 1): fresh a_i ~ pi_i(o_i) (reparameterised);
//      the joint action keeps the OTHER agents' executed actions from the batch and replaces
//      agent i's only, so each actor is judged against the behaviour it will actually meet
//      (this is our choice; MADDPG-style, not "all agents resampled");
//      L_actor_i = mean (alpha_i log pi_i - min_j Q_j(s, a)) + beta_coop L_BC_i
//      with the freshly updated critic of step 2; alpha_i is a constant here.
//      L_alpha_i = -log_alpha_i * mean(log pi_i + target_entropy) (log pi detached)
//   4. critic target <- (1 - tau) target + tau critic
// Every random draw comes from the agent's own stream (or from injected noise), and each agent
// owns its actor, optimiser and tape; in step 3 the critic is frozen (read only, no gradients of
// its own), so the agents share it and the numbers do not depend on the thread count or on timing.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "coopnav/nn/optim.hpp"
#include "coopnav/obs/layout.hpp"
#include "coopnav/rl/config.hpp"
#include "coopnav/rl/critic.hpp"
#include "coopnav/rl/policy.hpp"
#include "coopnav/rl/replay_buffer.hpp"

namespace coopnav {

// Behaviour-cloning samples per agent (paper eq. BC loss). Row weights make
//   L_BC_i = sum_b weight_b ||tanh(mu_i(o_b)) - a*_b||^2
// equal to mean over the coop rows + lambda * mean over agent i's individual rows.
struct BcBatch {
  std::vector<RlMatrix> windows;  // per agent (M_i*K x d_obs)
  std::vector<RlMatrix> actions;  // per agent (M_i x A) demo actions a*
  std::vector<RlMatrix> weights;  // per agent (M_i x 1)
  float beta = 0.0f;              // beta_coop for this update

  bool empty(int agent) const {
    return agent >= static_cast<int>(actions.size()) || actions[static_cast<std::size_t>(agent)].rows() == 0;
  }
};

// Injected standard-normal noise; empty vectors mean "draw from the agents' streams".
struct UpdateNoise {
  std::vector<RlMatrix> next_eps;  // per agent (B x A), for a'
  std::vector<RlMatrix> eps;       // per agent (B x A), for the actor step
};

struct UpdateStats {
  float critic_loss = 0.0f;
  float q_mean = 0.0f;                     // mean Q_1(s, a) over the batch
  float target_mean = 0.0f;                // mean y
  std::vector<float> actor_loss;           // per agent, SAC part + beta * BC
  std::vector<float> bc_loss;              // per agent, L_BC_i (0 without BC)
  std::vector<float> log_prob_mean;        // per agent
  std::vector<float> alpha;                // per agent, after the update
  std::vector<std::vector<float>> gate_mean;  // per agent, mean gate weight per expert
  // Non-finite guard (docs/reliability.md, section 5). Empty when every input, loss and gradient
  // was finite; otherwise names the NaN/Inf found (tensor, agent, row/column or parameter).
  // skipped: nothing was applied (a batch or noise input, the critic loss or a critic gradient
  // was non-finite; checked before the critic step). When only an agent's actor loss or gradient
  // is non-finite, that agent's actor and temperature steps are refused (its parameters and
  // moments untouched) while the critic and the other agents are updated; skipped stays false.
  std::string nonfinite;
  bool skipped = false;
};

// The observation layout a learner file records in its metadata: nothing for the paper's (files of
// the paper layout stay byte for byte what they were), else "obs_layout" = ObsLayout::Describe().
void RecordObsLayout(const ObsLayout& layout, nn::Metadata* metadata);
// Throws unless the layout `metadata` records (the paper's when it records none) is `layout`: a
// policy trained on one observation cannot read another. The message names `source` and both.
void CheckObsLayout(const nn::Metadata& metadata, const ObsLayout& layout, const std::string& source);

class MasacLearner {
 public:
  // Networks are initialised from forks of `rng`; each agent's stream is a fork too. The actors
  // read observations of `layout` (d_obs = layout.dim()); the critic the N of them and the actions.
  MasacLearner(const MasacConfig& config, int num_agents, Rng& rng, const ObsLayout& layout = ObsLayout::Paper());
  ~MasacLearner();
  MasacLearner(const MasacLearner&) = delete;
  MasacLearner& operator=(const MasacLearner&) = delete;

  // One full update. `bc` may be null (no cloning); `noise` may be null.
  UpdateStats Update(const ReplayBatch& batch, const BcBatch* bc = nullptr, const UpdateNoise* noise = nullptr);

  // Acting: a_i for every agent from its window (K x d_obs each, or B*K rows), stochastic from
  // the agent's own stream or deterministic tanh(mu). actions: (N x A) for single windows.
  void Act(const std::vector<RlMatrix>& windows, bool deterministic, RlMatrix* actions);
  // The gate weights (1 x N_e) of agent i's last Act.
  const RlMatrix& last_gate(int agent) const;

  // All learner state: actors, critic, target, log-alphas, Adam moments and steps, RNG streams.
  nn::TensorMap StateTensors() const;
  void LoadStateTensors(const nn::TensorMap& tensors, const std::string& source);
  // A learner file: StateTensors with the format, the team size and the layout (RecordObsLayout).
  // Load refuses a file of another layout (CheckObsLayout) before reading any tensor.
  void Save(const std::string& path) const;
  void Load(const std::string& path);

  int num_agents() const { return num_agents_; }
  const MasacConfig& config() const { return config_; }
  const ObsLayout& obs_layout() const { return layout_; }
  SquashedGaussianPolicy& policy(int agent);
  TwinCritic& critic() { return critic_; }
  TwinCritic& critic_target() { return critic_target_; }
  float alpha(int agent) const;
  float log_alpha(int agent) const;
  void set_threads(int threads) { config_.threads = threads; }
  // Every optimiser (actors, temperatures, critic) steps with its configured learning rate times
  // `scale` from now on (1 at construction). Not part of StateTensors: the trainer derives it
  // from its curriculum state (curriculum.lr_decay).
  void set_learning_rate_scale(float scale);
  float learning_rate_scale() const { return lr_scale_; }
  // Test hook called before every optimiser step ("critic", "agent<i>.actor", "agent<i>.alpha").
  void set_gradient_hook(nn::GradientHook hook) { gradient_hook_ = std::move(hook); }

 private:
  struct Agent;
  void NextActions(int i, const ReplayBatch& batch, const UpdateNoise* noise);
  void ActorStep(int i, const ReplayBatch& batch, const BcBatch* bc, const UpdateNoise* noise, UpdateStats* stats);
  template <typename F>
  void ForEachAgent(F&& f);
  // rl.actor_polyak > 0: each agent keeps an averaged actor, which deterministic acting flies.
  bool AveragesActor() const { return config_.actor_polyak > 0.0f; }

  MasacConfig config_;
  int num_agents_;
  ObsLayout layout_;
  std::vector<std::unique_ptr<Agent>> agents_;
  TwinCritic critic_;
  TwinCritic critic_target_;
  std::unique_ptr<nn::Adam> critic_adam_;
  nn::Tape critic_tape_;
  RlMatrix critic_input_, next_input_, next_joint_action_, target_, q_next_;
  nn::GradientHook gradient_hook_;
  float lr_scale_ = 1.0f;
};

}  // namespace coopnav
