#include "coopnav/rl/config.hpp"

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/rl/mappo.hpp"
#include "rl/config_json.hpp"

namespace coopnav {

void MasacConfig::Validate(const std::string& source) const {
  COOPNAV_THROW_UNLESS(window >= 1, source << ": /window: expected >= 1, got " << window);
  COOPNAV_THROW_UNLESS(hidden >= 1, source << ": /hidden: expected >= 1, got " << hidden);
  COOPNAV_THROW_UNLESS(num_experts >= 1, source << ": /num_experts: expected >= 1, got " << num_experts);
  COOPNAV_THROW_UNLESS(critic_hidden >= 1, source << ": /critic_hidden: expected >= 1, got " << critic_hidden);
  COOPNAV_THROW_UNLESS(batch_size >= 1, source << ": /batch_size: expected >= 1, got " << batch_size);
  COOPNAV_THROW_UNLESS(gamma >= 0.0f && gamma <= 1.0f, source << ": /gamma: expected in [0, 1], got " << gamma);
  COOPNAV_THROW_UNLESS(tau >= 0.0f && tau <= 1.0f, source << ": /tau: expected in [0, 1], got " << tau);
  COOPNAV_THROW_UNLESS(actor_polyak >= 0.0f && actor_polyak <= 1.0f,
                       source << ": /actor_polyak: expected in [0, 1], got " << actor_polyak);
  COOPNAV_THROW_UNLESS(initial_alpha > 0.0f, source << ": /initial_alpha: expected > 0, got " << initial_alpha);
  COOPNAV_THROW_UNLESS(replay_capacity >= 1, source << ": /replay_capacity: expected >= 1, got " << replay_capacity);
  COOPNAV_THROW_UNLESS(pair_quota <= scenario_quota,
                       source << ": /pair_quota: expected <= scenario_quota (" << scenario_quota << "), got "
                              << pair_quota);
  COOPNAV_THROW_UNLESS(scenario_quota <= coop_capacity,
                       source << ": /scenario_quota: expected <= coop_capacity (" << coop_capacity << "), got "
                              << scenario_quota);
  COOPNAV_THROW_UNLESS(ind_capacity >= 1, source << ": /ind_capacity: expected >= 1, got " << ind_capacity);
  COOPNAV_THROW_UNLESS(duplicate_copies >= 1, source << ": /duplicate_copies: expected >= 1, got " << duplicate_copies);
  COOPNAV_THROW_UNLESS(beta_min <= beta_max,
                       source << ": /beta_max: expected >= beta_min (" << beta_min << "), got " << beta_max);
  COOPNAV_THROW_UNLESS(bc_batch_size >= 1, source << ": /bc_batch_size: expected >= 1, got " << bc_batch_size);
  COOPNAV_THROW_UNLESS(threads >= 1, source << ": /threads: expected >= 1, got " << threads);
}

void MappoConfig::Validate(const std::string& source) const {
  COOPNAV_THROW_UNLESS(hidden >= 1, source << ": /hidden: expected >= 1, got " << hidden);
  COOPNAV_THROW_UNLESS(critic_hidden >= 1, source << ": /critic_hidden: expected >= 1, got " << critic_hidden);
  COOPNAV_THROW_UNLESS(log_std_min < log_std_max,
                       source << ": /log_std_max: expected > log_std_min (" << log_std_min << "), got " << log_std_max);
  COOPNAV_THROW_UNLESS(initial_log_std >= log_std_min && initial_log_std <= log_std_max,
                       source << ": /initial_log_std: expected in [log_std_min, log_std_max], got " << initial_log_std);
  COOPNAV_THROW_UNLESS(rollout_episodes >= 1, source << ": /rollout_episodes: expected >= 1, got " << rollout_episodes);
  COOPNAV_THROW_UNLESS(epochs >= 1, source << ": /epochs: expected >= 1, got " << epochs);
  COOPNAV_THROW_UNLESS(num_minibatches >= 1, source << ": /num_minibatches: expected >= 1, got " << num_minibatches);
  COOPNAV_THROW_UNLESS(window >= 1, source << ": /window: expected >= 1, got " << window);
  COOPNAV_THROW_UNLESS(chunk_length >= 1, source << ": /chunk_length: expected >= 1, got " << chunk_length);
  COOPNAV_THROW_UNLESS(gamma >= 0.0f && gamma <= 1.0f, source << ": /gamma: expected in [0, 1], got " << gamma);
  COOPNAV_THROW_UNLESS(gae_lambda >= 0.0f && gae_lambda <= 1.0f,
                       source << ": /gae_lambda: expected in [0, 1], got " << gae_lambda);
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
