// Drawings of a scenario seen from above. SVG: obstacles, moving-obstacle segments, start-goal
// pairs, A* paths and flown trajectories, for `coopnav-inspect render` and the trajectory plots
// of rollouts and evaluations. RGB raster: one moment of an episode (the Python environments'
// render()).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "coopnav/env/scenario.hpp"
#include "coopnav/env/world.hpp"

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

// An 8-bit RGB image, rows from the top (north, +y) down: pixel (row, col) is
// rgb[(row * width + col) * 3 + channel].
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // (height, width, 3)
};

// The arena of `model` from above at the take-off altitude, `pixels_per_metre` in (0, 100]: static
// obstacles by StaticDistance2D (the geometry of the A* grid) dark on light, and once `state` has
// started its moving boxes orange, its goals as green rings of radius r_goal and its UAVs as blue
// disks, red when they collided at the last step. Throws on a scale outside (0, 100] or an image
// above 16 million pixels.
RgbImage RenderTopView(const WorldModel& model, const WorldState& state, double pixels_per_metre = 10.0);

}  // namespace coopnav
