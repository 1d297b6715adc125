#include "coopnav/rl/config.hpp"

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/rl/mappo.hpp"
#include "rl/config_json.hpp"

namespace coopnav {

// Every field within the bounds of its field list (rl/config_json.hpp), then the rules between
// fields and the open bounds a list cannot state.
void MasacConfig::Validate(const std::string& source) const {
  detail::CheckFields(*this, source);
  COOPNAV_THROW_UNLESS(pair_quota <= scenario_quota,
                       source << ": /pair_quota: expected <= scenario_quota (" << scenario_quota << "), got "
                              << pair_quota);
  COOPNAV_THROW_UNLESS(scenario_quota <= coop_capacity,
                       source << ": /scenario_quota: expected <= coop_capacity (" << coop_capacity << "), got "
                              << scenario_quota);
  COOPNAV_THROW_UNLESS(beta_min <= beta_max,
                       source << ": /beta_max: expected >= beta_min (" << beta_min << "), got " << beta_max);
}

void MappoConfig::Validate(const std::string& source) const {
  detail::CheckFields(*this, source);
  COOPNAV_THROW_UNLESS(log_std_min < log_std_max,
                       source << ": /log_std_max: expected > log_std_min (" << log_std_min << "), got " << log_std_max);
  COOPNAV_THROW_UNLESS(initial_log_std >= log_std_min && initial_log_std <= log_std_max,
                       source << ": /initial_log_std: expected in [log_std_min, log_std_max], got " << initial_log_std);
  COOPNAV_THROW_UNLESS(clip_ratio > 0.0f && clip_ratio < 1.0f, source << ": /clip_ratio: expected in (0, 1), got " << clip_ratio);
  COOPNAV_THROW_UNLESS(reward_scale > 0.0f, source << ": /reward_scale: expected > 0, got " << reward_scale);
  COOPNAV_THROW_UNLESS(actor_lr > 0.0f, source << ": /actor_lr: expected > 0, got " << actor_lr);
  COOPNAV_THROW_UNLESS(critic_lr > 0.0f, source << ": /critic_lr: expected > 0, got " << critic_lr);
}

MasacConfig ParseMasacConfig(const std::string& json_text, const std::string& source) {
  return detail::ParseConfig<MasacConfig>(json_text, source);
}

MasacConfig LoadMasacConfig(const std::string& path) { return ParseMasacConfig(ReadFile(path), path); }

std::string MasacConfigToJson(const MasacConfig& config) { return detail::ConfigJson(config).dump(2); }

MappoConfig ParseMappoConfig(const std::string& json_text, const std::string& source) {
  return detail::ParseConfig<MappoConfig>(json_text, source);
}

MappoConfig LoadMappoConfig(const std::string& path) { return ParseMappoConfig(ReadFile(path), path); }

std::string MappoConfigToJson(const MappoConfig& config) { return detail::ConfigJson(config).dump(2); }

}  // namespace coopnav
