#include "coopnav/intervention/scored_escape.hpp"

#include <cmath>

#include "coopnav/env/world.hpp"

namespace coopnav {

ScoredEscape::ScoredEscape(const ScoredEscapeConfig& config, const BodyCorridor& corridor, const LidarConfig& lidar)
    : config_(config), corridor_(corridor), lidar_(lidar) {}

void ScoredEscape::Resize(int num_agents, const Eigen::Vector2d& /*bounds_min*/, const Eigen::Vector2d& /*bounds_max*/) {
  choices_.assign(num_agents, EscapeChoice{});
}

void ScoredEscape::Reset(const WorldState& /*state*/) {
  // No escape chosen yet this episode; the buffers keep their capacity, so the first choice of
  // an episode allocates nothing.
  for (EscapeChoice& e : choices_) e.Clear();
}

void ScoredEscape::Choose(const EscapeContext& c, EscapeHeading* heading) {
  const WorldState& s = c.state;
  const int i = c.agent;
  ChooseEscapeDirection(s.position[i].head<2>(), c.memory, s.lidar_ranges.row(i).data(), lidar_.num_rays,
                        lidar_.range, c.recent_motion, config_.score, corridor_, &choices_[i],
                        (s.goal[i] - s.position[i]).head<2>());
  heading->angle = choices_[i].angle();
  heading->dead_end = choices_[i].dead_end;
}

bool ScoredEscape::Start(const EscapeContext& c, EscapeHeading* heading) {
  Choose(c, heading);
  return true;
}

bool ScoredEscape::Follow(const EscapeContext& c, EscapeHeading* heading) {
  const float* ranges = c.state.lidar_ranges.row(c.agent).data();
  if (DirectionalClearance(ranges, lidar_.num_rays, heading->angle, corridor_) < config_.replan_clearance) {
    Choose(c, heading);  // the way flown has closed (a wall, or another UAV, came into it)
  } else if (config_.rescore_each_step) {
    const double current = heading->angle;
    Choose(c, heading);
    const EscapeChoice& escape = choices_[c.agent];
    int k_current = 0;
    double best_gap = 1e300;
    for (int k = 0; k < static_cast<int>(escape.candidates.size()); ++k) {
      const double gap = std::abs(std::remainder(escape.candidates[k].angle - current, 2.0 * M_PI));
      if (gap < best_gap) best_gap = gap, k_current = k;
    }
    // Keep the way flown: the candidate nearest to it (the same uniform direction, or the
    // opening it flies, whose direction turns as the UAV nears it).
    if (escape.candidates[escape.best].score < escape.candidates[k_current].score + config_.switch_margin)
      heading->angle = escape.candidates[k_current].angle;
  }
  return true;
}

}  // namespace coopnav
