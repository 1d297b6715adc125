// The path guide (ours, beyond the paper): the guided observation's path block
// (obs/guided_blocks.hpp) read off the planner follower's map and plan. Per UAV, the planned
// escape's sensed map and planner (PlannedEscape, intervention/planned_escape.hpp: SensedMap and
// MapPlanner), built from that UAV's own LiDAR scans only (and, with planner.skip_teammates, the
// teammates' positions whose returns stay off the map), integrated and replanned exactly as
// PlannerFollowerPolicy does (task/policy.hpp), and read instead of flown.
//
//   PathGuide guide(GuideConfig{}, model.config());
//   guide.Resize(model.num_agents(), bounds_min.head<2>(), bounds_max.head<2>());  // per scenario
//   guide.Reset(state);   // after WorldModel::Reset
//   guide.Update(state);  // after every WorldModel::Step
//   EncodePathGuide(guide.reading(i), guide.lookahead(), d_max, out);
//
// Agent i's reading, world frame (x, y):
//   lookahead_offset  the point MapPlanner::PlanBearing aims at (the farthest path point within
//                     planner.lookahead the UAV can fly to in a straight line; the goal for the
//                     path's last cell) minus the position; the follower flies its bearing;
//   remaining_length  |aim - position| + the path's length from the aim on, its last cell centre
//                     replaced by the goal: never shorter than the straight line to the goal;
//   has_path          the map shows a path; without one, StraightLineGuide (the goal's bearing
//                     and straight distance), as the follower then flies the goal's bearing.
// An arrived agent's map and plan stop (the planned escape integrates only agents still flying)
// and its reading keeps its last value from before the arrival: the agent hovers, its action is
// ignored, and a frozen reading needs no plan.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "coopnav/env/config.hpp"
#include "coopnav/intervention/planned_escape.hpp"
#include "coopnav/obs/guided_blocks.hpp"
#include "coopnav/task/policy.hpp"

namespace coopnav {

struct WorldState;  // env/world.hpp

struct GuideConfig {
  // The follower's planner: the planned escape's defaults with the teammates' returns left off
  // the maps. Its lookahead (m) is also the path block's scale (PathGuide::lookahead).
  PlannerConfig planner = FollowerPlanner();
};

class PathGuide {
 public:
  // `sim` gives the LiDAR and the UAV radius (the teammates' skip disc). Throws for a
  // planner.lookahead or planner.cell <= 0.
  PathGuide(const GuideConfig& config, const SimConfig& sim);

  // A new scenario: one map per agent over the horizontal bounds. Throws when the maps would
  // exceed kMaxFollowerCells (task/policy.hpp), as the follower does.
  void Resize(int num_agents, const Eigen::Vector2d& bounds_min, const Eigen::Vector2d& bounds_max);
  // The episode's start: fresh maps holding the reset scans, and every agent's first plan.
  void Reset(const WorldState& state);
  // After a simulator step: the scans of the agents still flying, their plans followed or
  // replanned (every planner.every steps, MapPlanner's rule), their readings.
  void Update(const WorldState& state);

  int num_agents() const { return static_cast<int>(readings_.size()); }
  const GuideReading& reading(int i) const;
  double lookahead() const { return config_.planner.lookahead; }
  const GuideConfig& config() const { return config_; }
  // The maps and plans per agent (diagnostics and tests).
  const PlannedEscape& plans() const { return plans_; }

 private:
  void CheckState(const WorldState& state, const char* call) const;
  void Read(const WorldState& state, int i);

  GuideConfig config_;
  SimConfig sim_;
  PlannedEscape plans_;
  std::vector<GuideReading> readings_;  // (N)
  bool reset_ = false;                  // Reset since the last Resize
};

}  // namespace coopnav
