#include "coopnav/core/version.hpp"

#include "coopnav_version_gen.hpp"

namespace coopnav {

std::string Version() { return COOPNAV_VERSION_STRING; }

}  // namespace coopnav
