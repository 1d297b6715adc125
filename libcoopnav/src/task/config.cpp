#include "coopnav/task/config.hpp"

#include "coopnav/core/io.hpp"
#include "env/config_json.hpp"
#include "task/config_json.hpp"

namespace coopnav {
namespace detail {

// EnvConfig's field list: the simulator's section beside the task sections, all at the top level.
template <typename Archive>
void Serialize(Archive* a, EnvConfig* c) {
  a->VisitSection("sim", &c->sim, "the simulator");
  Serialize(a, &c->task);
}

}  // namespace detail

TaskConfig ParseTaskConfig(const std::string& text, const std::string& source) {
  return detail::ParseConfig<TaskConfig>(text, source);
}
TaskConfig LoadTaskConfig(const std::string& path) { return ParseTaskConfig(ReadFile(path), path); }
TaskConfig PatchTaskConfig(TaskConfig base, const std::string& text, const std::string& source) {
  detail::PatchConfig(text, source, &base);
  return base;
}
ObsConfig ParseObsConfig(const std::string& text, const std::string& source) {
  return detail::ParseConfig<ObsConfig>(text, source);
}
RewardConfig ParseRewardConfig(const std::string& text, const std::string& source) {
  return detail::ParseConfig<RewardConfig>(text, source);
}
InterventionConfig ParseInterventionConfig(const std::string& text, const std::string& source) {
  return detail::ParseConfig<InterventionConfig>(text, source);
}
SafetyConfig ParseSafetyConfig(const std::string& text, const std::string& source) {
  return detail::ParseConfig<SafetyConfig>(text, source);
}

std::string TaskConfigToJson(const TaskConfig& config) { return detail::ConfigJson(config).dump(2) + "\n"; }

EnvConfig ParseEnvConfig(const std::string& text, const std::string& source) {
  return detail::ParseConfig<EnvConfig>(text, source);
}
EnvConfig LoadEnvConfig(const std::string& path) { return ParseEnvConfig(ReadFile(path), path); }
std::string EnvConfigToJson(const EnvConfig& config) { return detail::ConfigJson(config).dump(2) + "\n"; }

}  // namespace coopnav
