#include "coopnav/intervention/override_action.hpp"

#include <algorithm>
#include <cmath>

namespace coopnav {

Eigen::Vector3d OverrideAction(double angle, double z, double hold_z, const OverrideActionConfig& c) {
  return {c.speed * std::cos(angle), c.speed * std::sin(angle), std::clamp(c.altitude_gain * (hold_z - z), -1.0, 1.0)};
}

}  // namespace coopnav
