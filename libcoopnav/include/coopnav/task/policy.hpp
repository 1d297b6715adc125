// The policy interface every actor implements (scripted baselines here, the learned MoE actor
// in rl), and the two scripted sanity baselines of every results table.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "coopnav/core/rng.hpp"
#include "coopnav/obs/observation.hpp"

namespace coopnav {

class Policy {
 public:
  virtual ~Policy() = default;
  virtual std::string name() const = 0;
  // Called at every episode start.
  virtual void Reset(int /*num_agents*/) {}
  // One action per agent into `actions` (resized to (N, 3)), in [-1, 1]. Randomness only from `rng`.
  virtual void Act(const MultiAgentObs& obs, Rng& rng, Eigen::MatrixX3d* actions) = 0;
  // The gate weights of the last Act, (N, experts), for policies that have a gate (the MoE
  // actor); null otherwise. Rollouts average them into the gate-weight metric (S12).
  virtual const Eigen::MatrixXd* gate_weights() const { return nullptr; }
};

// Uniform actions in [-1, 1]^3.
class RandomPolicy : public Policy {
 public:
  std::string name() const override { return "random"; }
  void Act(const MultiAgentObs& obs, Rng& rng, Eigen::MatrixX3d* actions) override;
};

// Flies straight at the goal at full horizontal speed and holds the goal's altitude (the
// take-off altitude), using only the goal vector of the observation (indices 0-2).
class GreedyPolicy : public Policy {
 public:
  // `z_scale` (NavEnv::GoalZScale: d_max under S6) turns observation index 2 back into metres
  // for the altitude hold; `altitude_gain` is the vertical action per metre of altitude error.
  explicit GreedyPolicy(double z_scale = 1.0, double altitude_gain = 1.0)
      : z_scale_(z_scale), altitude_gain_(altitude_gain) {}
  std::string name() const override { return "greedy"; }
  void Act(const MultiAgentObs& obs, Rng& rng, Eigen::MatrixX3d* actions) override;

 private:
  double z_scale_;
  double altitude_gain_;
};

// "random" or "greedy"; `z_scale` as for GreedyPolicy.
std::unique_ptr<Policy> MakeScriptedPolicy(const std::string& name, double z_scale);
bool IsScriptedPolicy(const std::string& name);

}  // namespace coopnav
