// SVG drawings of a scenario seen from above: obstacles, moving-obstacle segments, start-goal
// pairs, A* paths and flown trajectories. Used by `coopnav-inspect render` and by the
// trajectory plots of rollouts and evaluations.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "coopnav/env/scenario.hpp"

namespace coopnav {

struct SvgOptions {
  double pixels_per_metre = 30.0;
  int variant = -1;                 // draw only this pair variant (-1: every base pair)
  bool astar_paths = true;          // draw the A* path of every drawn start-goal
  double uav_radius = 0.3;          // m, for the A* inflation
  std::string title;                // drawn above the map if not empty
  // Flown trajectories, one polyline per agent (metres); drawn over the map.
  std::vector<std::vector<Eigen::Vector3d>> trajectories;
  // Positions of the moving obstacles to draw (their segments are always drawn).
  std::vector<Eigen::Vector3d> moving_centers;
  // Adds a height-profile panel (z against step) under the map for the trajectories.
  bool height_profile = false;
};

std::string RenderScenarioSvg(const Scenario& scenario, const SvgOptions& options = {});

}  // namespace coopnav
