#include "coopnav/intervention/planned_escape.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "coopnav/env/world.hpp"
#include "env/grid_search.hpp"

namespace coopnav {
namespace {

// Extra cost (m) of entering a cell nearer a return than the clearance: finite, so a UAV that
// finds itself in such a cell (beside a wall) can leave it, and a one-cell gap in a far wall's
// returns is taken only when the way round is 20 m longer (the next scans close such gaps).
constexpr double kWallCost = 20.0;

}  // namespace

MapPlanner::MapPlanner(const SensedMap& map, const PlannerConfig& config) : config_(config) {
  const double cell = map.cell();
  distance_.assign(static_cast<std::size_t>(map.nx()) * map.ny(), 0.0f);
  const int reach = static_cast<int>(std::ceil(config_.margin / cell));
  for (int dy = -reach; dy <= reach; ++dy)
    for (int dx = -reach; dx <= reach; ++dx)
      if (std::hypot(dx, dy) * cell < config_.margin)
        stencil_.push_back({dx, dy, static_cast<float>(std::hypot(dx, dy) * cell)});
}

void MapPlanner::Reset() {
  path_.clear();
  steps_since_plan_ = 0;
}

void MapPlanner::BuildCostField(const SensedMap& map) {
  const float margin = static_cast<float>(config_.margin);
  const int nx = map.nx(), ny = map.ny();
  std::fill(distance_.begin(), distance_.end(), margin);
  for (const int c : map.occupied()) {
    const int cx = c % nx, cy = c / nx;
    for (const StencilCell& o : stencil_) {
      const int x = cx + o.dx, y = cy + o.dy;
      if (x < 0 || y < 0 || x >= nx || y >= ny) continue;
      float& d = distance_[static_cast<std::size_t>(y) * nx + x];
      d = std::min(d, o.distance);
    }
  }
}

bool MapPlanner::LineClear(const SensedMap& map, const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
  const double length = (b - a).norm();
  const int steps = std::max(1, static_cast<int>(std::ceil(length / (0.5 * map.cell()))));
  for (int k = 1; k <= steps; ++k) {
    const int c = map.IndexOf(a + (b - a) * (static_cast<double>(k) / steps));
    if (c < 0 || distance_[c] < config_.clearance) return false;
  }
  return true;
}

bool MapPlanner::Plan(const SensedMap& map, const Eigen::Vector2d& position, const Eigen::Vector2d& goal) {
  path_.clear();
  steps_since_plan_ = 0;
  const int start = map.IndexOf(position), target = map.IndexOf(goal);
  if (start < 0 || target < 0) return false;
  BuildCostField(map);
  const double inf = std::numeric_limits<double>::infinity();
  const double clearance = config_.clearance, margin = config_.margin;
  detail::GridAStar(
      map.nx(), map.ny(), map.cell(), start, target,
      [&](int index, double step) {
        if (index == target) return 0.0;
        if (map.occupied_cell(index)) return inf;
        const double d = distance_[index];
        if (d < clearance) return kWallCost;
        return margin > clearance ? step * (margin - d) / (margin - clearance) : 0.0;
      },
      &search_, &cells_);
  for (const int c : cells_) path_.push_back(map.CenterOf(c));
  return !path_.empty();
}

std::optional<double> MapPlanner::PlanBearing(SensedMap* map, const Eigen::Vector2d& position,
                                              const Eigen::Vector2d& goal, const float* ranges, int num_rays,
                                              double lidar_range, bool replan) {
  if (replan || path_.empty() || ++steps_since_plan_ >= config_.every) {
    map->ClearSeenThrough(position, ranges, num_rays, lidar_range);
    if (!Plan(*map, position, goal)) return std::nullopt;
  }
  // The path point nearest the UAV, then the farthest one within the lookahead in straight sight.
  std::size_t nearest = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < path_.size(); ++k) {
    const double d = (path_[k] - position).squaredNorm();
    if (d < best) best = d, nearest = k;
  }
  std::size_t aim = std::min(nearest + 1, path_.size() - 1);
  for (std::size_t k = aim + 1; k < path_.size(); ++k) {
    if ((path_[k] - position).norm() > config_.lookahead) break;
    if (LineClear(*map, position, path_[k])) aim = k;
  }
  aim_ = aim;
  aim_point_ = aim + 1 == path_.size() ? goal : path_[aim];
  const Eigen::Vector2d to = aim_point_ - position;
  if (to.squaredNorm() < 1e-12) return std::atan2(goal.y() - position.y(), goal.x() - position.x());
  return std::atan2(to.y(), to.x());
}

PlannedEscape::PlannedEscape(const PlannerConfig& config, const SimConfig& sim) : config_(config), sim_(sim) {}

void PlannedEscape::Resize(int num_agents, const Eigen::Vector2d& bounds_min, const Eigen::Vector2d& bounds_max) {
  maps_.assign(num_agents, SensedMap(bounds_min, bounds_max, config_.cell));
  planners_.clear();
  for (int i = 0; i < num_agents; ++i) planners_.emplace_back(maps_[i], config_);
}

void PlannedEscape::Integrate(int i, const WorldState& s) {
  teammates_.clear();
  if (config_.skip_teammates)
    for (int j = 0; j < s.num_agents(); ++j)
      if (j != i) teammates_.push_back(s.position[j].head<2>());
  // 0.1 m beyond the body: the LiDAR's range noise and a return at the sphere's horizontal edge.
  maps_[i].Integrate(s.position[i].head<2>(), s.lidar_ranges.row(i).data(), sim_.lidar.num_rays, sim_.lidar.range,
                     teammates_, sim_.uav.radius + 0.1);
}

void PlannedEscape::Reset(const WorldState& s) {
  for (int i = 0; i < s.num_agents(); ++i) {
    maps_[i].Reset();
    planners_[i].Reset();
    Integrate(i, s);
  }
}

void PlannedEscape::Observe(const WorldState& s) {
  for (std::size_t i = 0; i < maps_.size(); ++i)
    if (!s.arrived[i]) Integrate(static_cast<int>(i), s);
}

std::optional<double> PlannedEscape::Bearing(const WorldState& s, int i, bool replan) {
  return planners_[i].PlanBearing(&maps_[i], s.position[i].head<2>(), s.goal[i].head<2>(), s.lidar_ranges.row(i).data(),
                                  sim_.lidar.num_rays, sim_.lidar.range, replan);
}

namespace {
bool SetHeading(const std::optional<double>& bearing, EscapeHeading* heading) {
  if (bearing) heading->angle = *bearing;
  return bearing.has_value();
}
}  // namespace

bool PlannedEscape::Start(const EscapeContext& c, EscapeHeading* heading) {
  return SetHeading(Bearing(c.state, c.agent, /*replan=*/true), heading);
}

bool PlannedEscape::Follow(const EscapeContext& c, EscapeHeading* heading) {
  return SetHeading(Bearing(c.state, c.agent, /*replan=*/false), heading);
}

}  // namespace coopnav
