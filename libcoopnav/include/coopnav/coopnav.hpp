// Umbrella header: everything public in libcoopnav.
#pragma once

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/core/version.hpp"
