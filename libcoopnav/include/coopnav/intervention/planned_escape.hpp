// The planned escape (ours, beyond the paper): the override flies toward the first metres of the
// cheapest path to the goal on the UAV's own sensed map (sensed_map.hpp; cells never seen count
// free, so a path through the unknown is tried and replanned when the scans show a wall across
// it). The scored escape stays the fallback when the map shows no path. docs/intervention.md,
// "Planned escape".
#pragma once

#include <optional>
#include <vector>

#include "coopnav/env/config.hpp"
#include "coopnav/env/planning.hpp"
#include "coopnav/intervention/escape.hpp"
#include "coopnav/intervention/sensed_map.hpp"

namespace coopnav {

struct PlannerConfig {
  double cell = 0.25;           // m, edge of a sensed-map cell
  double clearance = 0.35;      // m, entering a cell nearer a return costs 20 m extra (radius + filter margin)
  double margin = 1.0;          // m, nearer a return a cell costs up to twice its length; in [clearance, 64 cell]
  double lookahead = 2.0;       // m, how far along the path the override aims
  int every = 5;                // steps between replans while an override follows a path
  bool skip_teammates = false;  // returns within radius + 0.1 m of a teammate stay off the map
};

// The cheapest path on one sensed map, and the bearing to fly along it.
class MapPlanner {
 public:
  MapPlanner(const SensedMap& map, const PlannerConfig& config);

  // Forgets the path (the episode's start).
  void Reset();
  // The bearing (rad from +x) toward the farthest point of the path within `lookahead` that the
  // UAV can fly to in a straight line clear of the returns. Replans (first clearing the cells
  // this scan sees through) when there is no path yet, every `every` steps, or with `replan`;
  // otherwise follows the stored path. nullopt when the goal cannot be reached on the map.
  std::optional<double> PlanBearing(SensedMap* map, const Eigen::Vector2d& position, const Eigen::Vector2d& goal,
                                    const float* ranges, int num_rays, double lidar_range, bool replan = false);
  // The last plan, cell centres from the UAV's cell to the goal's (empty when none).
  const std::vector<Eigen::Vector2d>& path() const { return path_; }
  // The point the last PlanBearing aimed at, path()[aim()] (the goal itself for the last index);
  // meaningful while path() is not empty (the path guide, task/path_guide.hpp, reads them).
  std::size_t aim() const { return aim_; }
  const Eigen::Vector2d& aim_point() const { return aim_point_; }

 private:
  void BuildCostField(const SensedMap& map);
  bool Plan(const SensedMap& map, const Eigen::Vector2d& position, const Eigen::Vector2d& goal);
  bool LineClear(const SensedMap& map, const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;

  PlannerConfig config_;
  std::vector<float> distance_;  // (nx * ny) m to the nearest occupied cell, capped at margin
  struct StencilCell {
    int dx, dy;
    float distance;  // m, from the centre cell
  };
  std::vector<StencilCell> stencil_;  // cell offsets within margin
  detail::GridSearchScratch search_;  // the A*'s buffers, reused by every plan
  std::vector<int> cells_;            // the last plan's cells
  std::vector<Eigen::Vector2d> path_;
  std::size_t aim_ = 0;                                  // index into path_ of the last aim
  Eigen::Vector2d aim_point_ = Eigen::Vector2d::Zero();  // m, the point itself
  int steps_since_plan_ = 0;
};

class PlannedEscape final : public EscapeStrategy {
 public:
  // `sim` gives the LiDAR and the UAV radius (the teammates' skip disc).
  PlannedEscape(const PlannerConfig& config, const SimConfig& sim);

  void Resize(int num_agents, const Eigen::Vector2d& bounds_min, const Eigen::Vector2d& bounds_max) override;
  void Reset(const WorldState& state) override;
  void Observe(const WorldState& state) override;
  bool Start(const EscapeContext& context, EscapeHeading* heading) override;
  bool Follow(const EscapeContext& context, EscapeHeading* heading) override;

  // Agent i's bearing (rad from +x) along its path on its own map (MapPlanner::PlanBearing with
  // its current scan; replanned as there, or at once with `replan`); nullopt when the map shows no
  // path. What Start and Follow fly, for a caller that flies the plan at every step (the planner
  // follower, task/policy.hpp).
  std::optional<double> Bearing(const WorldState& state, int i, bool replan);

  const SensedMap& map(int i) const { return maps_[i]; }
  const MapPlanner& planner(int i) const { return planners_[i]; }

 private:
  void Integrate(int i, const WorldState& state);

  PlannerConfig config_;
  SimConfig sim_;
  std::vector<SensedMap> maps_;            // (N)
  std::vector<MapPlanner> planners_;       // (N)
  std::vector<Eigen::Vector2d> teammates_;  // Integrate's buffer: the other agents' positions
};

}  // namespace coopnav
