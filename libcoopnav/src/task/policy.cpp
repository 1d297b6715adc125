#include "coopnav/task/policy.hpp"

#include <algorithm>
#include <cmath>

#include "coopnav/core/error.hpp"

namespace coopnav {
namespace {
constexpr double kArrivedNorm = 1e-9;  // no horizontal direction to fly in
}

void RandomPolicy::Act(const MultiAgentObs& obs, Rng& rng, Eigen::MatrixX3d* actions) {
  actions->resize(obs.num_agents(), kActionDim);
  for (int i = 0; i < obs.num_agents(); ++i)
    for (int c = 0; c < kActionDim; ++c) (*actions)(i, c) = rng.Uniform(-1.0, 1.0);
}

void GreedyPolicy::Act(const MultiAgentObs& obs, Rng& rng, Eigen::MatrixX3d* actions) {
  actions->resize(obs.num_agents(), kActionDim);
  for (int i = 0; i < obs.num_agents(); ++i) {
    const Eigen::Vector3d g = obs.current.row(i).segment<kObsGoalSize>(kObsGoalBegin).transpose().cast<double>();
    const Eigen::Vector2d xy = g.head<2>();
    const double norm = xy.norm();
    const Eigen::Vector2d dir = norm > kArrivedNorm ? Eigen::Vector2d(xy / norm) : Eigen::Vector2d::Zero();
    (*actions)(i, 0) = dir.x();
    (*actions)(i, 1) = dir.y();
    (*actions)(i, 2) = std::clamp(altitude_gain_ * g.z() * z_scale_, -1.0, 1.0);
  }
}

std::unique_ptr<Policy> MakeScriptedPolicy(const std::string& name, double z_scale) {
  if (name == "random") return std::make_unique<RandomPolicy>();
  if (name == "greedy") return std::make_unique<GreedyPolicy>(z_scale);
  COOPNAV_THROW("unknown scripted policy '" << name << "' (expected random or greedy)");
}

bool IsScriptedPolicy(const std::string& name) { return name == "random" || name == "greedy"; }

}  // namespace coopnav
