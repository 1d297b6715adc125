#pragma once

#include <string>

namespace coopnav {

// The library version, "MAJOR.MINOR.PATCH".
std::string Version();

}  // namespace coopnav
