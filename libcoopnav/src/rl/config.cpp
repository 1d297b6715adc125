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
  detail::CheckRules(*this, source);
}

void MappoConfig::Validate(const std::string& source) const {
  detail::CheckFields(*this, source);
  detail::CheckRules(*this, source);
}

namespace detail {

void CheckRules(const MasacConfig& c, const std::string& source) {
  COOPNAV_THROW_UNLESS(c.pair_quota <= c.scenario_quota,
                       source << ": /pair_quota: expected <= scenario_quota (" << c.scenario_quota << "), got "
                              << c.pair_quota);
  COOPNAV_THROW_UNLESS(c.scenario_quota <= c.coop_capacity,
                       source << ": /scenario_quota: expected <= coop_capacity (" << c.coop_capacity << "), got "
                              << c.scenario_quota);
  COOPNAV_THROW_UNLESS(c.beta_min <= c.beta_max,
                       source << ": /beta_max: expected >= beta_min (" << c.beta_min << "), got " << c.beta_max);
}

void CheckRules(const MappoConfig& c, const std::string& source) {
  COOPNAV_THROW_UNLESS(c.log_std_min < c.log_std_max,
                       source << ": /log_std_max: expected > log_std_min (" << c.log_std_min << "), got " << c.log_std_max);
  COOPNAV_THROW_UNLESS(c.initial_log_std >= c.log_std_min && c.initial_log_std <= c.log_std_max,
                       source << ": /initial_log_std: expected in [log_std_min, log_std_max], got " << c.initial_log_std);
  COOPNAV_THROW_UNLESS(c.clip_ratio > 0.0f && c.clip_ratio < 1.0f, source << ": /clip_ratio: expected in (0, 1), got " << c.clip_ratio);
  COOPNAV_THROW_UNLESS(c.reward_scale > 0.0f, source << ": /reward_scale: expected > 0, got " << c.reward_scale);
  COOPNAV_THROW_UNLESS(c.actor_lr > 0.0f, source << ": /actor_lr: expected > 0, got " << c.actor_lr);
  COOPNAV_THROW_UNLESS(c.critic_lr > 0.0f, source << ": /critic_lr: expected > 0, got " << c.critic_lr);
}

}  // namespace detail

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
