// The multi-UAV simulator: an immutable WorldModel built once from a Scenario, and a mutable
// WorldState that Reset/Step change (MuJoCo's mjModel/mjData split).
//
//   const WorldModel model(LoadScenario("maze_05"), SimConfig{});
//   WorldState state = model.MakeState();
//   model.Reset(/*seed=*/1, /*variant=*/0, &state);
//   Eigen::MatrixX3d actions = Eigen::MatrixX3d::Zero(model.num_agents(), 3);
//   while (!state.done) model.Step(actions, &state);
//
// Step does not allocate: all buffers live in WorldState, sized by MakeState().
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "coopnav/core/rng.hpp"
#include "coopnav/env/config.hpp"
#include "coopnav/env/scenario.hpp"

namespace coopnav {

enum class CollisionType : int { kStatic = 0, kAgent = 1, kDynamic = 2 };
inline constexpr int kNumCollisionTypes = 3;
const char* ToString(CollisionType type);

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class CollisionWorld;  // FCL lives behind this (src/env/collision_world.hpp)
class RayCaster;       // the LiDAR's acceleration structure (src/env/lidar.cpp)

// Everything that changes during an episode. Arrays are indexed by agent.
struct WorldState {
  bool started = false;        // false until the first Reset
  int step = 0;                // steps taken since reset
  bool done = false;           // all arrived, horizon reached, or a collision ended it
  bool truncated = false;      // done because the horizon T = max_steps was reached
  int variant = 0;             // pair variant index in Scenario::Variants()
  // Episode RNG, seeded by Reset's seed. LiDAR noise draws from it directly; every other use
  // has its own stream Rng(seed).Fork(k) (k = 1 moving-obstacle phase, 2 start jitter,
  // 3 command noise), so switching one noise option on leaves the other streams as they were.
  Rng rng{0};
  Rng command_rng{0};          // sim.uav.command_sigma noise; drawn from only when sigma > 0

  std::vector<Eigen::Vector3d> position;   // (N) metres
  std::vector<Eigen::Vector3d> velocity;   // (N) m/s
  std::vector<Eigen::Vector3d> goal;       // (N) metres
  std::vector<Eigen::Vector3d> start;      // (N) metres, after sim.start_jitter
  // (N) the clipped action of the last step, as commanded: sim.uav.command_sigma's noise is
  // applied to the flown command only, never stored here (0 for agents that had arrived).
  std::vector<Eigen::Vector3d> action;
  std::vector<char> arrived;               // (N) 0/1, never reset within an episode
  std::vector<int> arrival_step;           // (N) step at which the agent arrived, -1 if not
  // Collision events of the last step, per agent and type (0/1), and totals over the episode.
  std::vector<std::array<char, kNumCollisionTypes>> collided;       // (N)
  std::vector<std::array<int, kNumCollisionTypes>> collision_count; // (N)

  std::vector<Eigen::Vector3d> moving_center;  // (M) metres
  std::vector<double> moving_direction;        // (M) +1 towards `to`, -1 towards `from`

  // LiDAR of the current state: per agent, num_rays ranges (metres, `range` if no hit) and
  // num_sectors normalised readings in [0, 1].
  RowMatrixXf lidar_ranges;   // (N, num_rays) metres
  RowMatrixXf lidar_sectors;  // (N, num_sectors) in [0, 1]

  int num_agents() const { return static_cast<int>(position.size()); }
  bool AllArrived() const;
};

class WorldModel {
 public:
  // `num_agents` = 0 takes the scenario's own count; a larger count adds agents on a ring around
  // the scenario's starts (used by the scaling benchmark).
  WorldModel(Scenario scenario, SimConfig config, int num_agents = 0);
  ~WorldModel();
  WorldModel(WorldModel&&) noexcept;
  WorldModel& operator=(WorldModel&&) noexcept;
  WorldModel(const WorldModel&) = delete;
  WorldModel& operator=(const WorldModel&) = delete;

  const Scenario& scenario() const { return scenario_; }
  const SimConfig& config() const { return config_; }
  const std::vector<PairVariant>& variants() const { return variants_; }
  int num_agents() const { return num_agents_; }

  // A state with every buffer allocated for this model.
  WorldState MakeState() const;

  // Starts an episode: agents at the starts of `variant` at take-off altitude (displaced by
  // sim.start_jitter if set), velocity zero, moving obstacles at a random phase drawn from Rng(seed).
  void Reset(std::uint64_t seed, int variant, WorldState* state) const;

  // Advances one control step. `actions` is (N, 3) in [-1, 1] (clipped if outside; a non-finite
  // entry throws coopnav::Error naming agent and component). Arrived agents hover and ignore
  // their action. Throws if the episode is done or the state was never reset.
  void Step(const Eigen::MatrixX3d& actions, WorldState* state) const;

  // Recomputes state->lidar_* for the current positions (Reset and Step call it).
  void UpdateLidar(WorldState* state) const;

  // True if a UAV sphere at `p` touches anything static (obstacles, boundary, floor, ceiling).
  bool CollidesStatic(const Eigen::Vector3d& p) const;

  // Distance from `p` to the nearest static obstacle surface (FCL distance query).
  double StaticClearance(const Eigen::Vector3d& p) const;

  const RayCaster& ray_caster() const { return *rays_; }

 private:
  void MoveObstacles(WorldState* state) const;
  void ResolveDynamicContacts(WorldState* state) const;
  void MoveAgent(int i, const Eigen::Vector3d& command, WorldState* state) const;
  void JitterStarts(Rng* rng, WorldState* state) const;

  Scenario scenario_;
  SimConfig config_;
  int num_agents_ = 0;
  std::vector<PairVariant> variants_;
  std::unique_ptr<CollisionWorld> collision_;
  std::unique_ptr<RayCaster> rays_;
  // Starts and goals of agents beyond the scenario's own count (scaling benchmark), drawn once.
  std::vector<Eigen::Vector3d> extra_starts_, extra_goals_;
};

}  // namespace coopnav
