// Umbrella header: everything public in libcoopnav.
#pragma once

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/core/version.hpp"
#include "coopnav/env/config.hpp"
#include "coopnav/env/lidar.hpp"
#include "coopnav/env/planning.hpp"
#include "coopnav/env/render.hpp"
#include "coopnav/env/scenario.hpp"
#include "coopnav/env/world.hpp"
