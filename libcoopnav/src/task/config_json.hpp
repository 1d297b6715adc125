// Section readers for the task config, for other modules' loaders that embed these sections
// (e.g. a training config with "reward": {...}).
#pragma once

#include "core/json.hpp"
#include "coopnav/task/config.hpp"

namespace coopnav::detail {

void ReadObsConfig(const JsonView& view, ObsConfig* out);
void ReadRewardConfig(const JsonView& view, RewardConfig* out);
void ReadInterventionConfig(const JsonView& view, InterventionConfig* out);
void ReadSafetyConfig(const JsonView& view, SafetyConfig* out);
void ReadTaskConfig(const JsonView& view, TaskConfig* out);

Json ObsConfigJson(const ObsConfig& c);
Json RewardConfigJson(const RewardConfig& c);
Json InterventionConfigJson(const InterventionConfig& c);
Json SafetyConfigJson(const SafetyConfig& c);

}  // namespace coopnav::detail
