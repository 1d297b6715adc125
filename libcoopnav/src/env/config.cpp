#include "coopnav/env/config.hpp"

#include "env/config_json.hpp"

namespace coopnav {

SimConfig ParseSimConfig(const std::string& json_text, const std::string& source) {
  return detail::ParseConfig<SimConfig>(json_text, source);
}

SimConfig PatchSimConfig(SimConfig base, const std::string& json_text, const std::string& source) {
  detail::PatchConfig(json_text, source, &base);
  return base;
}

std::string SimConfigToJson(const SimConfig& config) { return detail::ConfigJson(config).dump(2); }

}  // namespace coopnav
