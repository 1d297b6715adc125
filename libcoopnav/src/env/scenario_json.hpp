// Scenario names inside other files (training configs, experiment plans), for their loaders.
#pragma once

#include "coopnav/env/scenario.hpp"
#include "core/json.hpp"

namespace coopnav::detail {

// The scenario the string at `where` names, loaded now rather than when a run first needs it
// (issue 21): a built-in name, a generated name, or a file that validates; with `pools`, also a
// pool generated:<type>:<a>-<b> (its first member is generated). A name that does not load throws
// at `where`, with the scenario's own error:
//   cfg.json: /train/final_eval/0: scenario 'maze_99' does not load: maze_99: no such file ...
Scenario LoadNamedScenario(const JsonView& where, bool pools, double uav_radius = 0.3);

}  // namespace coopnav::detail
