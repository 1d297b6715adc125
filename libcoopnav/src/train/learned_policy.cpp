#include "coopnav/train/learned_policy.hpp"

#include "coopnav/core/error.hpp"

namespace coopnav {

LearnedPolicy::LearnedPolicy(MasacLearner* learner, bool deterministic, std::string name)
    : learner_(learner), deterministic_(deterministic), name_(std::move(name)) {
  COOPNAV_THROW_UNLESS(learner_ != nullptr, "LearnedPolicy: null learner");
}

void LearnedPolicy::Act(const MultiAgentObs& obs, Rng& /*rng: each agent samples from its own stream*/,
                        Eigen::MatrixX3d* actions) {
  const int n = obs.num_agents();
  COOPNAV_THROW_UNLESS(n == learner_->num_agents(),
                       "LearnedPolicy: " << n << " agents in the observation, the policy was trained for " << learner_->num_agents());
  COOPNAV_THROW_UNLESS(obs.current.cols() == learner_->obs_layout().dim(),
                       "LearnedPolicy: observations of " << obs.current.cols() << " entries, the policy reads "
                                                         << learner_->obs_layout().dim() << " ("
                                                         << learner_->obs_layout().Describe() << ")");
  windows_.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) windows_[i] = obs.history[i];
  learner_->Act(windows_, deterministic_, &actions_);
  *actions = actions_.cast<double>();
  const Eigen::Index experts = learner_->last_gate(0).cols();
  gates_.resize(n, experts);
  for (int i = 0; i < n; ++i) gates_.row(i) = learner_->last_gate(i).row(0).cast<double>();
}

MappoPolicy::MappoPolicy(MappoLearner* learner, bool deterministic, std::string name)
    : learner_(learner), deterministic_(deterministic), name_(std::move(name)) {
  COOPNAV_THROW_UNLESS(learner_ != nullptr, "MappoPolicy: null learner");
}

void MappoPolicy::Act(const MultiAgentObs& obs, Rng& /*rng: the learner's acting stream*/, Eigen::MatrixX3d* actions) {
  COOPNAV_THROW_UNLESS(obs.num_agents() == learner_->num_agents(),
                       "MappoPolicy: " << obs.num_agents() << " agents in the observation, the policy was trained for "
                                       << learner_->num_agents());
  learner_->Act(obs, deterministic_, &actions_);
  *actions = actions_.cast<double>();
}

}  // namespace coopnav
