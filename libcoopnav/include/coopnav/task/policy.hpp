// The policy interface every actor implements (scripted baselines here, the learned MoE actor
// in rl), the two scripted sanity baselines of every results table, and the planner follower,
// the strongest scripted bar (docs/task.md, "Policies and rollouts").
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "coopnav/core/rng.hpp"
#include "coopnav/intervention/override_action.hpp"
#include "coopnav/intervention/planned_escape.hpp"
#include "coopnav/obs/observation.hpp"

namespace coopnav {

class WorldModel;   // env/world.hpp
struct WorldState;  // env/world.hpp

class Policy {
 public:
  virtual ~Policy() = default;
  virtual std::string name() const = 0;
  // Called at every episode start.
  virtual void Reset(int /*num_agents*/) {}
  // One action per agent into `actions` (resized to (N, 3)), in [-1, 1]. Randomness only from `rng`.
  virtual void Act(const MultiAgentObs& obs, Rng& rng, Eigen::MatrixX3d* actions) = 0;
  // The same, given also the world the observation was built from (`state`, in `model`): what the
  // episode runner (RunEpisode) calls. By default the world is ignored and Act decides, so a policy
  // acts on its observation alone, as every learned policy and the greedy and random baselines
  // do. A policy that acts on each UAV's own sensing beyond the observation overrides it (the
  // planner follower: each UAV's LiDAR ranges, position and goal, the bounds and the LiDAR's
  // geometry) and says in its comment what it reads.
  virtual void ActInWorld(const WorldModel& /*model*/, const WorldState& /*state*/, const MultiAgentObs& obs, Rng& rng,
                          Eigen::MatrixX3d* actions) {
    Act(obs, rng, actions);
  }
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

// The planner of the follower "follower": the planned escape's defaults (the shipped preset's),
// with the teammates' returns left off the maps (planner.skip_teammates). Without that, two UAVs
// meeting head-on without noise (maze_03, 6 of its 8 variants) each map the other as a wall and
// stall in a mirror-symmetric stand-off; with it they plan through each other and the safety
// filter's agent constraints pass them (docs/task.md, "Policies and rollouts").
PlannerConfig FollowerPlanner();

// The planner follower (ours, not the paper's): at every step each UAV flies at full horizontal
// speed towards the look-ahead point of the cheapest path to its goal on its own sensed map, and
// holds its goal's altitude. The map and the plan are the planned escape's (PlannedEscape,
// intervention/planned_escape.hpp: SensedMap and MapPlanner, replanned every `planner.every`
// steps), built from the UAV's own LiDAR scans only; no scenario geometry enters it. Where the
// map shows no path, the UAV flies its goal's bearing (as greedy). The environment's safety filter
// and override act on its command as on any policy's. It reads, per UAV, only its LiDAR ranges,
// position, goal and arrival from the world state (and, with planner.skip_teammates, the
// teammates' positions, which the filter's agent constraints share too), and the bounds, LiDAR
// and UAV radius from the model. docs/task.md, "Policies and rollouts".
class PlannerFollowerPolicy : public Policy {
 public:
  // `action`: the command's horizontal speed (full) and altitude gain.
  explicit PlannerFollowerPolicy(PlannerConfig planner = FollowerPlanner(), OverrideActionConfig action = {1.0, 1.0});
  ~PlannerFollowerPolicy() override;
  std::string name() const override { return "follower"; }
  void Reset(int num_agents) override;
  // Throws: the follower needs the UAVs' scans (ActInWorld).
  void Act(const MultiAgentObs& obs, Rng& rng, Eigen::MatrixX3d* actions) override;
  void ActInWorld(const WorldModel& model, const WorldState& state, const MultiAgentObs& obs, Rng& rng,
                  Eigen::MatrixX3d* actions) override;
  // Agent i's map and plan (after an ActInWorld; diagnostics and tests).
  const PlannedEscape* plans() const { return plans_.get(); }

 private:
  PlannerConfig planner_;
  OverrideActionConfig action_;
  std::unique_ptr<PlannedEscape> plans_;  // the maps and planners per agent, rebuilt at each episode's start
};

// The most sensed-map cells (over all agents) the planner follower allocates: about 22 bytes each
// with the planner's buffers, so 5e7 cells are about 1.1 GB. A larger team or arena is refused up
// front (a 1 km arena at 0.25 m cells is 1.6e7 cells per agent).
inline constexpr double kMaxFollowerCells = 5e7;

// The scripted policies by name: "random", "greedy", "follower".
const std::vector<std::string>& ScriptedPolicyNames();
// A ScriptedPolicyNames() entry; `z_scale` as for GreedyPolicy.
std::unique_ptr<Policy> MakeScriptedPolicy(const std::string& name, double z_scale);
bool IsScriptedPolicy(const std::string& name);

}  // namespace coopnav
