// The task layer's configuration: observation, reward and intervention sections. Each parses
// from a JSON object with strict validation (ranges checked, unknown keys rejected, messages
// naming file and JSON pointer), so a training config can embed them as sections
//   { "obs": {...}, "reward": {...}, "intervention": {...}, "safety": {...} }
// data/configs/task.json holds every default.
#pragma once

#include <string>

#include "coopnav/obs/observation.hpp"
#include "coopnav/intervention/config.hpp"
#include "coopnav/task/reward.hpp"
#include "coopnav/task/safety_filter.hpp"

namespace coopnav {

struct TaskConfig {
  ObsConfig obs;
  RewardConfig reward;
  InterventionConfig intervention;
  SafetyConfig safety;
};

// Parses a JSON object whose keys are a subset of {"obs", "reward", "intervention", "safety"}; missing
// sections and fields keep their defaults. `source` names the text in error messages.
TaskConfig ParseTaskConfig(const std::string& json_text, const std::string& source);
TaskConfig LoadTaskConfig(const std::string& path);
// The same sections read over `base`: what the text leaves out keeps `base`'s value (e.g. an
// evaluation's intervention or safety settings over a trained team's task config).
TaskConfig PatchTaskConfig(TaskConfig base, const std::string& json_text, const std::string& source);
// One section on its own (the object that would sit under its key).
ObsConfig ParseObsConfig(const std::string& json_text, const std::string& source);
RewardConfig ParseRewardConfig(const std::string& json_text, const std::string& source);
InterventionConfig ParseInterventionConfig(const std::string& json_text, const std::string& source);
SafetyConfig ParseSafetyConfig(const std::string& json_text, const std::string& source);

// The resolved config as JSON text (every field), written next to a run's outputs.
std::string TaskConfigToJson(const TaskConfig& config);

}  // namespace coopnav
