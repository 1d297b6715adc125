// A UAV's own map of its flight level, built from its LiDAR scans, and the escape that plans on it
// (ours, beyond the paper; InterventionConfig::plan_cell > 0, off by default).
//
// The escape of S8 scores directions from the current scan and the visit counts only, so it knows
// no more of the maze than it sees now: in maze_02's slalom it leaves the first pocket, loses sight
// of the wall behind it and flies back through the gap it came from (docs/task.md, "Planned
// escape"). This map remembers every return the UAV has seen; the planned escape flies the first
// metres of the cheapest path to the goal on it, cells never seen counted free (the optimistic
// planning of navigation in unknown terrain: a path through the unknown is tried, and replanned
// when the scans show a wall across it). Only what the UAV senses enters: its returns, and the
// arena's bounds it also knows for the visit memory.
//
//   SensedMap map(bounds_min, bounds_max, intervention_config);
//   map.Integrate(position, ranges, num_rays, lidar_range);  // after every scan (+ teammates to leave out)
//   if (auto bearing = map.PlanBearing(position, goal, ranges, num_rays, lidar_range)) fly(*bearing);
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "coopnav/env/planning.hpp"
#include "coopnav/task/intervention.hpp"

namespace coopnav {

class SensedMap {
 public:
  // The grid (cells of config.plan_cell > 0 metres) covers the horizontal bounds.
  SensedMap(const Eigen::Vector2d& bounds_min, const Eigen::Vector2d& bounds_max, const InterventionConfig& config);

  // Forgets every return and the path (the episode's start).
  void Reset();
  // Marks the cells holding the scan's returns occupied, and those between the returns of
  // neighbouring rays that lie closer together than 0.15 times their range (one surface, seen
  // at a grazing angle). Ray i points at 2 pi i / num_rays (S4); a ray reading lidar_range or
  // more has no return. Does not allocate once every cell has been
  // seen at most once per episode (the list of occupied cells keeps its capacity). Returns within
  // skip_radius of one of `skip` (the teammates' positions, with plan_skip_teammates) are left
  // out, and no surface is joined across them.
  void Integrate(const Eigen::Vector2d& position, const float* ranges, int num_rays, double lidar_range,
                 const std::vector<Eigen::Vector2d>& skip = {}, double skip_radius = 0.0);

  // The bearing (rad from +x) of the planned escape: the farthest point of the path within
  // plan_lookahead metres that the UAV can fly to in a straight line clear of the returns.
  // Replans (first clearing the occupied cells this scan sees through: a moving obstacle that
  // has gone, a spurious return) when there is no path yet, when plan_every steps have passed
  // since the last plan, or when `replan` is set; otherwise follows the stored path. nullopt
  // when the goal cannot be reached on the map.
  std::optional<double> PlanBearing(const Eigen::Vector2d& position, const Eigen::Vector2d& goal,
                                    const float* ranges, int num_rays, double lidar_range, bool replan = false);

  bool Occupied(const Eigen::Vector2d& p) const;
  int num_occupied() const { return static_cast<int>(occupied_.size()); }
  // The last plan, cell centres from the UAV's cell to the goal's (empty when none).
  const std::vector<Eigen::Vector2d>& path() const { return path_; }

 private:
  int IndexOf(const Eigen::Vector2d& p) const;  // -1 outside the grid
  void Mark(const Eigen::Vector2d& p);            // the cell of a return (or between two) occupied
  Eigen::Vector2d CenterOf(int index) const;
  void ClearSeenThrough(const Eigen::Vector2d& position, const float* ranges, int num_rays, double lidar_range);
  void BuildCostField();
  bool Plan(const Eigen::Vector2d& position, const Eigen::Vector2d& goal);
  bool LineClear(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;
  void Rays(int num_rays);

  InterventionConfig config_;
  Eigen::Vector2d origin_;
  double cell_;
  int nx_, ny_;
  std::vector<char> occupied_cell_;     // (nx * ny) 1 = a return seen in it and not seen through since
  std::vector<std::uint32_t> hit_scan_;  // (nx * ny) the last scan with a return in it
  std::vector<int> occupied_;           // indices of the occupied cells
  std::vector<float> distance_;         // (nx * ny) distance to the nearest occupied cell, capped at plan_margin
  std::vector<Eigen::Vector2d> ray_directions_;
  struct StencilCell {
    int dx, dy;
    float distance;  // m, from the centre cell
  };
  std::vector<StencilCell> stencil_;    // cell offsets within plan_margin
  detail::GridSearchScratch search_;    // the A*'s buffers, reused by every plan
  std::vector<int> cells_;              // the last plan's cells
  std::vector<Eigen::Vector2d> path_;
  std::uint32_t scan_ = 0;              // scans integrated this episode
  int steps_since_plan_ = 0;
};

}  // namespace coopnav
