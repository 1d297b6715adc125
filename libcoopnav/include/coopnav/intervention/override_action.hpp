// The override's action (S8): fly the escape heading at a fraction of full horizontal speed and
// hold the take-off altitude. docs/intervention.md, "Override action".
#pragma once

#include <Eigen/Core>

namespace coopnav {

struct OverrideActionConfig {
  double speed = 0.8;          // fraction of full horizontal speed
  double altitude_gain = 1.0;  // vertical action per metre of altitude error, clipped to [-1, 1]
};

// The action (forward, lateral, vertical) in [-1, 1]^3 flying `angle` from altitude z to hold_z.
Eigen::Vector3d OverrideAction(double angle, double z, double hold_z, const OverrideActionConfig& config);

}  // namespace coopnav
