// The task layer's configuration: observation, reward and intervention sections. Each parses
// from a JSON object with strict validation (ranges checked, unknown keys rejected, messages
// naming file and JSON pointer), so a training config can embed them as sections
//   { "obs": {...}, "reward": {...}, "intervention": {...}, "safety": {...} }
// data/configs/task.json holds every default. EnvConfig adds the simulator's "sim" section: what
// one NavEnv runs with, as one object.
#pragma once

#include <string>

#include "coopnav/env/config.hpp"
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

// What one NavEnv runs with (NavEnv(sim, task)): the simulator section and the task sections, as
// one JSON object whose keys are a subset of {"sim", "obs", "reward", "intervention", "safety"}
// (the sections of a training config of the same names), e.g.
//   {"sim": {"max_steps": 120}, "reward": {"w_d": 2.0}}
struct EnvConfig {
  SimConfig sim;
  TaskConfig task;
};

// Reads such an object over the defaults with the sections' own field lists: missing sections and
// fields keep their defaults; unknown keys, wrong types and out-of-range values throw naming
// `source` and the JSON pointer (`config: /reward/w_d: ...`).
EnvConfig ParseEnvConfig(const std::string& json_text, const std::string& source);
EnvConfig LoadEnvConfig(const std::string& path);
// Every field as JSON text: "sim" and the four task sections.
std::string EnvConfigToJson(const EnvConfig& config);

}  // namespace coopnav
