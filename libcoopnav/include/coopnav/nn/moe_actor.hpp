// The network part of the MoE actor (SPEC S9). The rl module adds the noise, the tanh squash and
// the log-probability on top of Forward().
//
//   window (B*K x d_obs) -> proj Linear(d_obs -> H) + ReLU at every step -> LSTM(H), last hidden
//   -> fc Linear(H -> H) + ReLU = h
//   omega (B x d_omega) -> gate MLP(d_omega -> H -> N_e), ReLU hidden -> softmax = g (B x N_e)
//   expert k: mu_k = Linear(H -> A)(h), log_sigma_k = Linear(H -> A)(h)
//   mu = sum_k g_k mu_k;  log_sigma = clamp(sum_k g_k log_sigma_k, -5, 2)  (paper eq. MoE fusion)
// The single-head variant ("w/o MoE") has no gate and one head; its gate output is all ones (B x 1).
//
// Parameter names (torch state_dict of the module in docs/nn.md): proj.*, lstm.*, fc.*,
// gate.0.*, gate.2.*, experts.<k>.mu.*, experts.<k>.log_sigma.*
#pragma once

#include <vector>

#include "coopnav/nn/modules.hpp"

namespace coopnav::nn {

struct MoeActorConfig {
  Index obs_dim = 33;        // d_obs, features of one observation (SPEC S6)
  Index window = 16;         // K, observations per sample, oldest first
  Index hidden = 128;        // width of proj, LSTM, fc and the gate's hidden layer
  Index omega_dim = 4;       // features of omega (from the newest observation)
  Index num_experts = 4;     // N_e
  Index action_dim = 3;      // A
  bool use_moe = true;       // false: single head, no gate (ablation "w/o MoE")
  float log_sigma_min = -5.0f;
  float log_sigma_max = 2.0f;

  // Throws coopnav::Error naming the first bad field.
  void Validate() const;
};

struct ActorOutput {
  Var mu;         // (B x A)
  Var log_sigma;  // (B x A), clamped
  Var gate;       // (B x N_e) softmax weights; (B x 1) ones for the single-head variant
};

// Buffers of the no-tape path; results in mu, log_sigma and gate. Reused between calls, so a
// steady stream of same-sized calls does not allocate.
struct ActorWorkspace {
  Matrix mu, log_sigma, gate;
  Matrix proj, h, gate_hidden, gate_logits, head;
  LstmWorkspace lstm;
};

struct ExpertHead {
  Linear mu;
  Linear log_sigma;
};

class MoeActor : public Module {
 public:
  MoeActor() = default;
  MoeActor(const MoeActorConfig& config, Rng& rng);

  // window: (B*K x d_obs), row b*K + t is sample b's observation t (t = K-1 newest);
  // omega: (B x d_omega).
  ActorOutput Forward(Tape& tape, Var window, Var omega);

  // The same network without a tape (acting): any batch, usually 1.
  void Infer(const Matrix& window, const Matrix& omega, ActorWorkspace* workspace) const;

  void CollectParameters(const std::string& prefix, std::vector<NamedParameter>* out) override;

  const MoeActorConfig& config() const { return config_; }
  Linear& proj() { return proj_; }
  Lstm& lstm() { return lstm_; }
  Linear& fc() { return fc_; }
  Mlp& gate() { return gate_; }
  std::vector<ExpertHead>& experts() { return experts_; }

 private:
  void CheckInputs(Index window_rows, Index window_cols, Index omega_rows, Index omega_cols) const;

  MoeActorConfig config_;
  Linear proj_;
  Lstm lstm_;
  Linear fc_;
  Mlp gate_;  // empty in the single-head variant
  std::vector<ExpertHead> experts_;
};

}  // namespace coopnav::nn
