// The stochastic policy of one agent on top of nn::MoeActor (SPEC S9): a tanh-squashed Gaussian.
//   u = mu + exp(log_sigma) * eps,  eps ~ N(0, I) supplied by the caller (or drawn from an Rng)
//   a = tanh(u)
//   log pi(a|o) = sum_j [ -eps_j^2 / 2 - log_sigma_j - log(2 pi) / 2 ] - sum_j log(1 - tanh(u_j)^2)
// with the tanh correction computed stably as log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)).
// The deterministic action is tanh(mu). omega is read from the newest observation of each window
// (SPEC S6 indices 29-32), so callers only hand over windows.
#pragma once

#include <vector>

#include "coopnav/core/rng.hpp"
#include "coopnav/nn/moe_actor.hpp"
#include "coopnav/obs/layout.hpp"
#include "coopnav/rl/config.hpp"

namespace coopnav {

// The actor network's configuration as MasacConfig describes it, for observations of `obs_dim`
// entries (the paper's 33 by default; omega at indices 29-32 in every layout), omega 4, A 3.
nn::MoeActorConfig ActorNetworkConfig(const MasacConfig& config, int obs_dim = kObsDim);

// The tape results of one policy evaluation on a batch of B windows.
struct PolicySample {
  nn::Var action;                // (B x A) a = tanh(u)
  nn::Var log_prob;              // (B x 1) log pi(a|o) with the tanh correction
  nn::Var deterministic_action;  // (B x A) tanh(mu)
  nn::Var gate;                  // (B x N_e) gate weights ((B x 1) ones for the single head)
  nn::Var clone_action;          // (M x A) tanh(mu) of the cloning windows, when Sample got them
};

// Scratch of the no-tape path, reused between calls.
struct PolicyWorkspace {
  nn::ActorWorkspace actor;
  nn::Matrix omega;  // (B x 4)
  nn::Matrix u;      // (B x A)
};

class SquashedGaussianPolicy {
 public:
  SquashedGaussianPolicy() = default;
  SquashedGaussianPolicy(const nn::MoeActorConfig& config, Rng& rng);

  // Records the policy on `tape`. windows: (B*K x d_obs) row b*K + k (k = K-1 newest);
  // eps: (B x A) standard-normal noise. The windows and eps must outlive nothing (copied).
  // With `clone_windows` (M*K x d_obs, behaviour cloning), those M windows go through the same
  // forward pass, stacked under the B sampled ones (one pass of B + M rows: larger matrix
  // products and half the ops of two passes), and clone_action is tanh(mu) of their rows.
  PolicySample Sample(nn::Tape& tape, const nn::Matrix& windows, const nn::Matrix& eps,
                      const nn::Matrix* clone_windows = nullptr);
  // Only tanh(mu) (and the gate): for behaviour cloning.
  nn::Var DeterministicAction(nn::Tape& tape, const nn::Matrix& windows, nn::Var* gate = nullptr);

  // The same maths without a tape. action (B x A), log_prob (B x 1) may be null; gate weights
  // stay in workspace->actor.gate.
  void Act(const nn::Matrix& windows, const nn::Matrix& eps, nn::Matrix* action, nn::Matrix* log_prob,
           PolicyWorkspace* workspace) const;
  // Deterministic action tanh(mu) without a tape (evaluation).
  void ActDeterministic(const nn::Matrix& windows, nn::Matrix* action, PolicyWorkspace* workspace) const;

  // omega (B x 4) of the newest observation of each window.
  void ExtractOmega(const nn::Matrix& windows, nn::Matrix* omega) const;

  nn::MoeActor& network() { return network_; }
  const nn::MoeActor& network() const { return network_; }
  int window() const { return static_cast<int>(network_.config().window); }
  int action_dim() const { return static_cast<int>(network_.config().action_dim); }
  int num_gates() const { return network_.config().use_moe ? static_cast<int>(network_.config().num_experts) : 1; }

 private:
  nn::MoeActor network_;
  nn::Matrix omega_scratch_;    // tape path: copied into the tape as a constant
  nn::Matrix stacked_scratch_;  // tape path: sampled and cloning windows, stacked
};

// Fills `eps` (rows x cols) with standard-normal draws from `rng`, row by row.
void FillNormal(Rng& rng, Eigen::Index rows, Eigen::Index cols, nn::Matrix* eps);

}  // namespace coopnav
