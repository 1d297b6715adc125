// Section reader for the simulator config, for loaders that embed it ("sim": {...}).
#pragma once

#include "coopnav/env/config.hpp"
#include "core/json.hpp"

namespace coopnav::detail {

void ReadSimConfig(const JsonView& view, SimConfig* out);
Json SimConfigJson(const SimConfig& c);

}  // namespace coopnav::detail
