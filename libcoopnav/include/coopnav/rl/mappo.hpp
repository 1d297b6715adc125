// MAPPO, the on-policy baseline of the paper's "Comparison with Baseline Methods" (SPEC S6):
// decentralised actors on MAPPO's 21-dim view of each agent's observation (indices 0-13 and
// 22-28: no LiDAR delta, no omega), a centralised value function V(s) on the global state
// s = [o_1 || ... || o_N] (N * 33, as the MASAC critic sees it), GAE(lambda), the clipped
// surrogate objective, value clipping, an entropy bonus, minibatch epochs, advantage
// normalisation, Adam with global-norm gradient clipping.
//
// Policy of agent i (choices written down in docs/mappo.md):
//   mu = MLP(view_i) (21 -> hidden -> hidden -> 3, ReLU), or with `recurrent` (rMAPPO, the
//   reference implementation's usual configuration) mu = MLP(LSTM(window_i)) over the agent's
//   K-window of views (K x 21 -> LSTM hidden -> hidden -> 3), zero initial state for every
//   window, the window padded with the episode's first observation as the environment pads the
//   MASAC actor's (S6); the value function is then V(LSTM(window of s)) likewise.
//   log_sigma: one learned (1 x 3) vector
//   per actor, state-independent (as in the MAPPO reference implementation), clamped to
//   [log_std_min, log_std_max];  u = mu + sigma * eps,  a = tanh(u)  (tanh squashing).
//   The buffer stores the pre-squash sample u. The tanh correction of log pi(a) depends on u
//   only, so it cancels in the ratio pi_new / pi_old; the update works with the Gaussian
//   log-density of u and the Gaussian entropy (the squashed entropy has no closed form).
//
// One Update over a rollout (several whole episodes of the team):
//   1. V(s_t), V(s'_t) for every step with the pre-update critic; GAE over the step sequence:
//        delta_t = r_t + gamma (1 - terminated_t) V(s'_t) - V(s_t)
//        A_t     = delta_t + gamma lambda (1 - end_t) A_{t+1},   R_t = A_t + V(s_t)
//      (a truncated last step bootstraps from V of its final state, a terminal one does not);
//   2. advantages normalised over all active agent-steps of the rollout;
//   3. `epochs` passes, each over `num_minibatches` shuffled minibatches of team steps (recurrent:
//      of whole chunks of `chunk_length` consecutive steps of one episode, MappoChunks):
//        value loss  = mean 0.5 max((V - R)^2, (V_old + clip(V - V_old, -c_v, c_v) - R)^2)
//        policy loss = -mean min(rho A, clip(rho, 1 - c, 1 + c) A) - entropy_coef * H,
//        rho = exp(log pi(u) - log pi_old(u)), over the agent-steps where the agent was active
//        (not yet arrived: an arrived agent's command is ignored by the simulator).
// The team reward r_t = r_team + sum_i r_i (times reward_scale) is shared, so one advantage
// serves every agent.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "coopnav/core/rng.hpp"
#include "coopnav/nn/modules.hpp"
#include "coopnav/nn/optim.hpp"
#include "coopnav/nn/safetensors.hpp"
#include "coopnav/obs/layout.hpp"
#include "coopnav/obs/observation.hpp"
#include "coopnav/rl/replay_buffer.hpp"
#include "coopnav/rl/value_norm.hpp"
#include "coopnav/task/policy.hpp"

namespace coopnav {

struct MappoConfig {
  // ---- networks ----
  int hidden = 64;              // width of both hidden layers of each actor MLP
  int critic_hidden = 128;      // width of both hidden layers of the value MLP
  bool shared_actor = true;     // one actor for all agents (parameter sharing, MAPPO's default)
  float initial_log_std = -0.5f;  // log sigma at start (sigma ~ 0.61 before tanh)
  float log_std_min = -5.0f;    // the clamp of log sigma (as the MoE actor of S9)
  float log_std_max = 2.0f;
  // rMAPPO: LSTM actor and critic over the K-window (`window` must equal obs.history, checked
  // where both are known: ParseMappoTrainConfig). Off: the MLP on the current view and state.
  bool recurrent = false;
  int window = 16;              // K, the observations of each recurrent input (oldest first)

  // ---- schedule ----
  int rollout_episodes = 4;     // whole team episodes collected per update
  int epochs = 5;               // passes over the rollout per update
  int num_minibatches = 4;      // minibatches per epoch (team steps split evenly)
  int chunk_length = 10;        // recurrent only: steps per chunk (the reference's data_chunk_length)

  // ---- objective ----
  float gamma = 0.99f;
  float gae_lambda = 0.95f;
  float clip_ratio = 0.2f;        // c of the clipped surrogate
  float value_clip = 0.2f;        // c_v of value clipping (in scaled-reward units); <= 0: off
  float entropy_coef = 0.01f;
  float value_coef = 1.0f;        // weight of the value loss (own optimiser, so a pure scale)
  float reward_scale = 0.1f;      // rewards are multiplied by this before GAE (S7 bonuses are O(10))
  // Value normalisation (the reference implementation's ValueNorm, rl/value_norm.hpp): the
  // critic regresses (R - mean) / std of the running return statistics, its outputs are
  // de-normalised for GAE, and value_clip is then in normalised units. Off: the critic regresses
  // the scaled returns directly (docs/mappo.md, "The algorithm").
  bool value_norm = false;
  bool normalize_advantages = true;

  // ---- optimiser ----
  float actor_lr = 3e-4f;
  float critic_lr = 1e-3f;
  float max_grad_norm = 0.5f;     // global L2 norm per network; <= 0: off

  // Throws coopnav::Error naming the first bad field (`source` prefixes the message): each field
  // against the bounds of its field list (src/rl/config_json.hpp, the same as a config file's),
  // then the rules between fields.
  void Validate(const std::string& source = "MappoConfig") const;
};

// Parses the JSON object with MappoConfig's field names; missing fields keep their defaults,
// unknown keys and out-of-range values throw naming the file and JSON pointer.
MappoConfig ParseMappoConfig(const std::string& json_text, const std::string& source);
MappoConfig LoadMappoConfig(const std::string& path);
std::string MappoConfigToJson(const MappoConfig& config);

// (N x 33) observations -> (N x 21) MAPPO views (layout.hpp MappoObsIndices).
void MappoViews(const RlMatrix& obs, RlMatrix* views);

// GAE(lambda) over a sequence of steps of one or more consecutive episodes (all (T) long).
// next_values[t] = V(s_{t+1}), the state after step t (for an episode's last step its final
// state); terminated[t]: the episode ended in a terminal state (no bootstrap); ends[t]: step t
// is the last of its episode (terminal or truncated). Writes advantages and returns (T).
void ComputeGae(const std::vector<float>& rewards, const std::vector<float>& values,
                const std::vector<float>& next_values, const std::vector<char>& terminated,
                const std::vector<char>& ends, float gamma, float lambda, std::vector<float>* advantages,
                std::vector<float>* returns);

// The chunks of a rollout: runs of at most `length` consecutive steps that never cross an episode
// end (ends[t]: step t ends its episode; the last step must). Returns (first step, steps) pairs
// in step order; every step is in exactly one chunk.
std::vector<std::pair<int, int>> MappoChunks(const std::vector<char>& ends, int size, int length);

// The K-window of every step of a rollout of whole episodes, as source rows: entry t * K + k
// (k = K - 1 newest) is the step whose observation fills slot k of step t's window, clamped to
// the first step of t's episode (the environment fills the window with the first observation at
// reset, S6). With `next`, the window after step t: the same shifted by one, its newest slot
// (entry t * K + K - 1) holding -1 for "next_obs of step t".
std::vector<int> MappoWindowRows(const std::vector<char>& ends, int size, int window, bool next);

// One team step as collected.
struct MappoStep {
  const RlMatrix* obs = nullptr;       // (N x 33) o_t
  const RlMatrix* next_obs = nullptr;  // (N x 33) o_{t+1} (the final observation at an episode end)
  const RlMatrix* raw_action = nullptr;  // (N x 3) pre-squash sample u_t
  const RlMatrix* log_prob = nullptr;    // (N x 1) Gaussian log-density of u_t at acting time
  const std::vector<char>* active = nullptr;  // (N) the agent had not arrived when acting
  float reward = 0.0f;                 // r_t = r_team + sum_i r_i (unscaled)
  bool terminated = false;             // terminal state reached (no bootstrap)
  bool end = false;                    // last step of the episode (terminated or truncated)
};

// The on-policy rollout of whole episodes. Storage grows on demand and is kept by Clear().
class MappoRolloutBuffer {
 public:
  MappoRolloutBuffer(int num_agents, int reserve_steps = 0);

  void Add(const MappoStep& step);
  void Clear() { size_ = 0; }
  // Drops the steps after the last episode end (an episode cut off by a stop request).
  void DropUnfinishedEpisode();
  int size() const { return size_; }
  int num_agents() const { return num_agents_; }
  // True if every episode in the buffer has ended (the update needs whole episodes).
  bool complete() const { return size_ == 0 || ends_[static_cast<std::size_t>(size_ - 1)] != 0; }

  // Row t of each (T x ...) block.
  const RlMatrix& states() const { return states_; }            // (cap x N*33) s_t
  const RlMatrix& next_states() const { return next_states_; }  // (cap x N*33) s_{t+1}
  const RlMatrix& views() const { return views_; }              // (cap x N*21) per agent 21 columns
  const RlMatrix& raw_actions() const { return raw_actions_; }  // (cap x N*3)
  const RlMatrix& log_probs() const { return log_probs_; }      // (cap x N)
  const RlMatrix& active() const { return active_; }            // (cap x N) 0/1
  const std::vector<float>& rewards() const { return rewards_; }
  const std::vector<char>& terminated() const { return terminated_; }
  const std::vector<char>& ends() const { return ends_; }

  // The stored steps under `prefix` (checkpoints); Load throws naming `source` and the tensor if
  // a tensor is missing or its shape does not fit this buffer's agent count.
  void SaveTensors(const std::string& prefix, nn::TensorMap* out) const;
  void LoadTensors(const nn::TensorMap& in, const std::string& prefix, const std::string& source);

 private:
  void Grow(int capacity);
  int num_agents_;
  int size_ = 0;
  RlMatrix states_, next_states_, views_, raw_actions_, log_probs_, active_;
  std::vector<float> rewards_;
  std::vector<char> terminated_, ends_;
  RlMatrix scratch_views_;
};

// Injected noise for a reproducible Update: the minibatch order of every epoch.
struct MappoUpdateNoise {
  // (epochs) each a permutation of 0..T-1 (recurrent: of the chunk indices of MappoChunks).
  std::vector<std::vector<int>> permutations;
};

struct MappoUpdateStats {
  float value_loss = 0.0f;     // mean over minibatches
  float policy_loss = 0.0f;    // surrogate part only, mean over minibatches and actors
  float entropy = 0.0f;        // mean Gaussian entropy per agent (nats)
  float approx_kl = 0.0f;      // mean (log pi_old - log pi) over the last epoch
  float clip_fraction = 0.0f;  // share of active agent-steps with |rho - 1| > c, last epoch
  float advantage_mean = 0.0f;  // before normalisation
  float return_mean = 0.0f;
  float explained_variance = 0.0f;  // 1 - Var(R - V_old) / Var(R)
  int steps = 0;
  // Non-finite guard (docs/reliability.md, section 5): empty when every input, loss and gradient
  // was finite. Otherwise names the first NaN/Inf; the update stopped there, before that
  // optimiser step. skipped: no step at all was applied (a rollout input, a value or an
  // advantage was non-finite, or the very first step was refused).
  std::string nonfinite;
  bool skipped = false;
};

// The tape pieces of the losses, shared by the learner and the tests.
// log N(u; mu, exp(log_sigma)) per row: (B x A) u, (B x A) mu, (1 x A) or (B x A) log_sigma -> (B x 1).
nn::Var GaussianLogProb(nn::Tape& tape, const nn::Matrix& u, nn::Var mu, nn::Var log_sigma);
// -mean min(rho A, clip(rho, 1 - c, 1 + c) A), rho = exp(log_prob - old_log_prob); all (B x 1).
nn::Var ClippedSurrogateLoss(nn::Tape& tape, nn::Var log_prob, const nn::Matrix& old_log_prob,
                             const nn::Matrix& advantages, float clip_ratio);
// mean 0.5 max((V - R)^2, (V_old + clip(V - V_old, -c, c) - R)^2); c <= 0: mean 0.5 (V - R)^2.
nn::Var ClippedValueLoss(nn::Tape& tape, nn::Var values, const nn::Matrix& old_values, const nn::Matrix& returns,
                         float value_clip);
// Without a tape: the tanh-squash correction -sum_j log(1 - tanh(u_j)^2) per row (B x 1), so that
// log pi(a = tanh(u)) = GaussianLogProb + SquashCorrection.
void SquashCorrection(const nn::Matrix& u, nn::Matrix* out);

class MappoLearner {
 public:
  // Networks are initialised from forks of `rng`; acting and minibatch shuffling draw from
  // their own forked streams (saved with the learner).
  MappoLearner(const MappoConfig& config, int num_agents, Rng& rng);
  ~MappoLearner();
  MappoLearner(const MappoLearner&) = delete;
  MappoLearner& operator=(const MappoLearner&) = delete;

  // obs: (N x 33) current observations (MLP actors only). actions (N x 3) = tanh(u)
  // (deterministic: tanh(mu)); raw (N x 3) u and log_prob (N x 1) Gaussian log-density of u may
  // be null.
  void Act(const RlMatrix& obs, bool deterministic, RlMatrix* actions, RlMatrix* raw = nullptr,
           RlMatrix* log_prob = nullptr);
  // The same from what the environment returns: the current observations, or with `recurrent`
  // each agent's (K x 33) history.
  void Act(const MultiAgentObs& obs, bool deterministic, RlMatrix* actions, RlMatrix* raw = nullptr,
           RlMatrix* log_prob = nullptr);
  // V(s) -> (B x 1): MLP critic on (B x N*33) states; recurrent critic on (B*K x N*33) windows
  // (row b*K + k, k = K - 1 newest).
  void Values(const RlMatrix& states, RlMatrix* values) const;

  // One PPO update over the whole episodes of `buffer` (buffer.complete() must hold).
  MappoUpdateStats Update(const MappoRolloutBuffer& buffer, const MappoUpdateNoise* noise = nullptr);

  // Actors, critic, log stds, Adam moments, RNG streams, update count and (with
  // config.value_norm only, so files without it are unchanged) the value-normalisation statistics.
  nn::TensorMap StateTensors() const;
  void LoadStateTensors(const nn::TensorMap& tensors, const std::string& source);
  void Save(const std::string& path) const;
  void Load(const std::string& path);
  // FNV-1a over every tensor of StateTensors (determinism checks).
  std::uint64_t Hash() const;

  int num_agents() const { return num_agents_; }
  int num_actors() const { return static_cast<int>(actors_.size()); }
  const MappoConfig& config() const { return config_; }
  // Agent i's actor index (0 when shared).
  int actor_of(int agent) const { return config_.shared_actor ? 0 : agent; }
  // The MLP of actor k (recurrent: the head after its LSTM) and, recurrent only, its LSTM.
  nn::Mlp& actor(int k);
  nn::Lstm& actor_lstm(int k);
  nn::Parameter& log_std(int k);
  nn::Mlp& critic() { return critic_; }
  nn::Lstm& critic_lstm() { return critic_lstm_; }
  long updates() const { return updates_; }
  // The return statistics (updated only with config.value_norm).
  const ValueNorm& value_norm() const { return value_norm_; }
  // Test hook called before every optimiser step ("critic", "actor<k>").
  void set_gradient_hook(nn::GradientHook hook) { gradient_hook_ = std::move(hook); }

 private:
  struct Actor;
  MappoConfig config_;
  int num_agents_;
  std::vector<std::unique_ptr<Actor>> actors_;
  // mu of actor `a` for (B x 21) views, or recurrent (B*K x 21) windows.
  nn::Var ActorForward(Actor& a, const nn::Matrix& input);
  // Acting from views_ ((N x 21), recurrent (N*K x 21)): draws every agent's noise.
  void Sample(bool deterministic, RlMatrix* actions, RlMatrix* raw, RlMatrix* log_prob);
  nn::Mlp critic_;
  nn::Lstm critic_lstm_;  // recurrent only
  std::unique_ptr<nn::Adam> critic_adam_;
  Rng act_rng_{0};
  Rng update_rng_{0};
  nn::Tape tape_;
  long updates_ = 0;
  ValueNorm value_norm_;
  // Scratch of Act.
  RlMatrix obs_, views_, window_views_, agent_input_;
  nn::MlpWorkspace act_ws_;
  // One per actor: batch-1 inference keeps packed copies of its LSTM's weights there, which
  // actors taking turns on one workspace would repack at every call.
  std::vector<nn::LstmWorkspace> act_lstm_ws_;
  nn::GradientHook gradient_hook_;
};

}  // namespace coopnav
