#include "coopnav/rl/critic.hpp"

#include "coopnav/core/error.hpp"
#include "coopnav/rl/replay_buffer.hpp"

namespace coopnav {

TwinCritic::TwinCritic(int state_dim, int joint_action_dim, int hidden, Rng& rng) {
  COOPNAV_THROW_UNLESS(state_dim > 0 && joint_action_dim > 0 && hidden > 0,
                       "TwinCritic: expected positive sizes, got " << state_dim << ", " << joint_action_dim << ", "
                                                                   << hidden);
  const std::vector<nn::Index> sizes = {state_dim + joint_action_dim, hidden, hidden, 1};
  Rng r1 = rng.Fork(1), r2 = rng.Fork(2);
  q1_ = nn::Mlp(sizes, r1);
  q2_ = nn::Mlp(sizes, r2);
}

TwinQ TwinCritic::Forward(nn::Tape& tape, nn::Var input, nn::ParamUse use) {
  return {q1_.Forward(tape, input, use), q2_.Forward(tape, input, use)};
}

void TwinCritic::InferMin(const nn::Matrix& input, nn::Matrix* q_min, nn::Matrix* q1, nn::Matrix* q2) {
  const nn::Matrix& a = q1_.Infer(input, &ws1_);
  const nn::Matrix& b = q2_.Infer(input, &ws2_);
  EnsureShape(q_min, a.rows(), 1);
  *q_min = a.cwiseMin(b);
  if (q1) *q1 = a;
  if (q2) *q2 = b;
}

void TwinCritic::CollectParameters(const std::string& prefix, std::vector<nn::NamedParameter>* out) {
  q1_.CollectParameters(prefix + "q1.", out);
  q2_.CollectParameters(prefix + "q2.", out);
}

}  // namespace coopnav
