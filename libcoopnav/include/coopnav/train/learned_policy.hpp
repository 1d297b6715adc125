// The trained actors of both algorithms behind the task layer's Policy interface, so that
// rollouts, the evaluator and the experiment runner treat learned and scripted policies alike:
// LearnedPolicy (MASAC) and MappoPolicy (MAPPO).
#pragma once

#include <string>
#include <vector>

#include "coopnav/rl/mappo.hpp"
#include "coopnav/rl/masac.hpp"
#include "coopnav/task/policy.hpp"

namespace coopnav {

class LearnedPolicy : public Policy {
 public:
  // `learner` must outlive the policy. Deterministic: tanh(mu) (evaluation); otherwise sampled
  // from each agent's own stream (training).
  LearnedPolicy(MasacLearner* learner, bool deterministic, std::string name = "masac");

  std::string name() const override { return name_; }
  void Act(const MultiAgentObs& obs, Rng& rng, Eigen::MatrixX3d* actions) override;
  const Eigen::MatrixXd* gate_weights() const override { return &gates_; }

 private:
  MasacLearner* learner_;
  bool deterministic_;
  std::string name_;
  std::vector<RlMatrix> windows_;  // (N) each (K x d_obs)
  RlMatrix actions_;               // (N x A)
  Eigen::MatrixXd gates_;          // (N x experts) of the last Act
};

// The trained MAPPO actors (RunRollouts, evaluation).
class MappoPolicy : public Policy {
 public:
  // `learner` must outlive the policy. Deterministic: tanh(mu); otherwise sampled from the
  // learner's acting stream.
  MappoPolicy(MappoLearner* learner, bool deterministic, std::string name = "mappo");
  std::string name() const override { return name_; }
  void Act(const MultiAgentObs& obs, Rng& rng, Eigen::MatrixX3d* actions) override;

 private:
  MappoLearner* learner_;
  bool deterministic_;
  std::string name_;
  RlMatrix actions_;
};

}  // namespace coopnav
