#include "coopnav/task/path_guide.hpp"

#include <cmath>
#include <optional>

#include "coopnav/core/error.hpp"
#include "coopnav/env/world.hpp"

namespace coopnav {

PathGuide::PathGuide(const GuideConfig& config, const SimConfig& sim)
    : config_(config), sim_(sim), plans_(config.planner, sim) {
  COOPNAV_THROW_UNLESS(config.planner.lookahead > 0.0,
                       "path guide: planner.lookahead must be > 0 m, got " << config.planner.lookahead);
  COOPNAV_THROW_UNLESS(config.planner.cell > 0.0, "path guide: planner.cell must be > 0 m, got " << config.planner.cell);
}

void PathGuide::Resize(int num_agents, const Eigen::Vector2d& bounds_min, const Eigen::Vector2d& bounds_max) {
  COOPNAV_THROW_UNLESS(num_agents >= 0, "path guide: num_agents must be >= 0, got " << num_agents);
  COOPNAV_THROW_UNLESS((bounds_max.array() > bounds_min.array()).all(),
                       "path guide: empty bounds (" << bounds_min.transpose() << ") to (" << bounds_max.transpose()
                                                    << ")");
  const double cell = config_.planner.cell;
  const double cells =
      std::ceil((bounds_max.x() - bounds_min.x()) / cell) * std::ceil((bounds_max.y() - bounds_min.y()) / cell);
  COOPNAV_THROW_UNLESS(cells * num_agents <= kMaxFollowerCells,
                       "path guide: " << num_agents << " sensed maps of " << cells << " cells (planner cell " << cell
                                      << " m) exceed the limit of " << kMaxFollowerCells
                                      << " cells (kMaxFollowerCells)");
  plans_.Resize(num_agents, bounds_min, bounds_max);
  readings_.assign(num_agents, GuideReading{});
  reset_ = false;
}

void PathGuide::CheckState(const WorldState& s, const char* call) const {
  COOPNAV_THROW_UNLESS(s.num_agents() == num_agents(), "path guide: " << call << " with " << s.num_agents()
                                                                      << " agents, resized for " << num_agents());
  COOPNAV_THROW_UNLESS(static_cast<int>(s.lidar_ranges.rows()) == num_agents() &&
                           static_cast<int>(s.lidar_ranges.cols()) == sim_.lidar.num_rays &&
                           static_cast<int>(s.goal.size()) == num_agents() &&
                           static_cast<int>(s.arrived.size()) == num_agents(),
                       "path guide: " << call << ": the state's LiDAR is (" << s.lidar_ranges.rows() << ", "
                                      << s.lidar_ranges.cols() << "), expected (" << num_agents() << ", "
                                      << sim_.lidar.num_rays << "), with " << s.goal.size() << " goals and "
                                      << s.arrived.size() << " arrival flags");
}

void PathGuide::Reset(const WorldState& s) {
  CheckState(s, "Reset");
  plans_.Reset(s);
  for (int i = 0; i < num_agents(); ++i) {
    if (s.arrived[i])
      readings_[i] = StraightLineGuide((s.goal[i] - s.position[i]).head<2>(), lookahead());
    else
      Read(s, i);
  }
  reset_ = true;
}

void PathGuide::Update(const WorldState& s) {
  COOPNAV_THROW_UNLESS(reset_, "path guide: Update before Reset");
  CheckState(s, "Update");
  plans_.Observe(s);
  for (int i = 0; i < num_agents(); ++i)
    if (!s.arrived[i]) Read(s, i);
}

const GuideReading& PathGuide::reading(int i) const {
  COOPNAV_THROW_UNLESS(i >= 0 && i < num_agents(), "path guide: agent " << i << " outside [0, " << num_agents() << ")");
  return readings_[i];
}

void PathGuide::Read(const WorldState& s, int i) {
  const Eigen::Vector2d p = s.position[i].head<2>(), goal = s.goal[i].head<2>();
  // The follower's call (PlannerFollowerPolicy::ActInWorld): one per agent and step, so that the
  // plans replan when the follower's would.
  const std::optional<double> bearing = plans_.Bearing(s, i, /*replan=*/false);
  GuideReading& r = readings_[i];
  if (!bearing) {
    r = StraightLineGuide(goal - p, lookahead());
    return;
  }
  const MapPlanner& planner = plans_.planner(i);
  const std::vector<Eigen::Vector2d>& path = planner.path();
  r.lookahead_offset = planner.aim_point() - p;
  r.remaining_length = r.lookahead_offset.norm();
  Eigen::Vector2d at = planner.aim_point();
  for (std::size_t k = planner.aim() + 1; k < path.size(); ++k) {
    const Eigen::Vector2d& next = k + 1 == path.size() ? goal : path[k];
    r.remaining_length += (next - at).norm();
    at = next;
  }
  r.has_path = true;
}

}  // namespace coopnav
