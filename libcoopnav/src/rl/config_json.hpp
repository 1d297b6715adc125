// Section reader for the MASAC config, for loaders that embed it ("rl": {...}).
#pragma once

#include "coopnav/rl/config.hpp"
#include "core/json.hpp"

namespace coopnav::detail {

void ReadMasacConfig(const JsonView& view, MasacConfig* out);

}  // namespace coopnav::detail
