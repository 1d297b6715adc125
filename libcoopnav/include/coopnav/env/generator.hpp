// Procedural scenarios of the built-in families (basic, local_optima, dynamic, test): fresh mazes
// for training variety and for measuring generalisation on layouts no policy has seen. Not the
// paper's (docs/scenario-format.md, "Generated scenarios"). The same (type, seed, options) gives
// the same scenario on every machine (the project's own Rng, no <random> distributions).
//
//   const Scenario s = GenerateScenario(ScenarioType::kLocalOptima, /*seed=*/7);
//   LoadScenario("generated:local_optima:7");  // the same scenario, by name
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "coopnav/env/scenario.hpp"

namespace coopnav {

// Out of range is a coopnav::Error naming the option. Besides the ranges below, each family needs
// a shortest side of at least 10 (basic), 12 (local_optima, dynamic) or 16 m (test), and the
// shorter side must fit `agents` 1.5 m apart with 2.5 m to the side edges.
struct GeneratorOptions {
  // Arena (x, y) extent, metres, each side 10..200; zero = the family's built-in size (FamilySize).
  Eigen::Vector2d size = Eigen::Vector2d::Zero();
  int agents = 2;                                       // UAVs per pair, 1..8
  int pairs = 2;                                        // base start-goal pairs, 1..16
  double uav_radius = 0.3;                              // metres, for the validity checks
};

// A valid scenario of `type` (it passes ParseScenario: every pair A*-checked, starts and goals
// free). Throws coopnav::Error for options out of range, or when no valid layout was found within
// the attempt budget (names type, seed and options).
Scenario GenerateScenario(ScenarioType type, std::uint64_t seed, const GeneratorOptions& options = {});

// The same scenario as scenario JSON (docs/scenario-format.md), for `coopnav-inspect generate`.
std::string GenerateScenarioJson(ScenarioType type, std::uint64_t seed, const GeneratorOptions& options = {});

// The arena of the built-in mazes of `type`: basic and local_optima 20 x 20 m (maze_01..06),
// dynamic 60 x 40 m (maze_07), test 30 x 30 m (maze_mix). Obstacle counts are drawn for this
// area and grow or shrink with the area of a different `size`.
Eigen::Vector2d FamilySize(ScenarioType type);

// "basic" | "local_optima" | "dynamic" | "test" (the JSON "type" values); throws otherwise.
ScenarioType ParseScenarioType(const std::string& text);

}  // namespace coopnav
