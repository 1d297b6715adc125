// The centralised twin-Q critic (SPEC S9): two independent MLP(N*d_obs + N*A -> H -> H -> 1) with
// ReLU, on s = concat of all agents' current observations and the joint action (agent-major).
// Parameter names: "q1.0.weight", ..., "q2.4.bias" (torch.nn.Sequential inside q1 / q2).
#pragma once

#include "coopnav/nn/modules.hpp"

namespace coopnav {

struct TwinQ {
  nn::Var q1;  // (B x 1)
  nn::Var q2;  // (B x 1)
};

class TwinCritic : public nn::Module {
 public:
  TwinCritic() = default;
  TwinCritic(int state_dim, int joint_action_dim, int hidden, Rng& rng);

  // input: (B x state_dim + joint_action_dim) = [s, a]. With nn::ParamUse::kFrozen the critic's
  // parameters take no gradient (the actors' losses only differentiate through it).
  TwinQ Forward(nn::Tape& tape, nn::Var input, nn::ParamUse use = nn::ParamUse::kTrain);
  // min(Q1, Q2) (B x 1) without a tape; `q1`, `q2` may be null.
  void InferMin(const nn::Matrix& input, nn::Matrix* q_min, nn::Matrix* q1 = nullptr, nn::Matrix* q2 = nullptr);

  void CollectParameters(const std::string& prefix, std::vector<nn::NamedParameter>* out) override;

  int input_dim() const { return static_cast<int>(q1_.layers().front().in_features()); }
  nn::Mlp& q1() { return q1_; }
  nn::Mlp& q2() { return q2_; }

 private:
  nn::Mlp q1_, q2_;
  nn::MlpWorkspace ws1_, ws2_;
};

}  // namespace coopnav
