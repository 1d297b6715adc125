#include <catch2/catch.hpp>

#include <algorithm>
#include <string>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/task/config.hpp"
#include "core/json.hpp"

using namespace coopnav;

namespace {
// The object keys of `j`, recursively, as "/a/b" paths.
void KeyPaths(const detail::Json& j, const std::string& prefix, std::vector<std::string>* out) {
  if (!j.is_object()) return;
  for (const auto& [k, v] : j.items()) {
    if (k == "description") continue;
    out->push_back(prefix + "/" + k);
    KeyPaths(v, prefix + "/" + k, out);
  }
}
}  // namespace

TEST_CASE("data/configs/task.json holds exactly the code's defaults", "[task][config]") {
  const std::string text = ReadFile(std::string(COOPNAV_SOURCE_DIR) + "/data/configs/task.json");
  const TaskConfig parsed = ParseTaskConfig(text, "task.json");
  CHECK(TaskConfigToJson(parsed) == TaskConfigToJson(TaskConfig{}));
  // ... and spells out every key, so a new coefficient cannot be missing from it.
  std::vector<std::string> in_file, in_code;
  KeyPaths(detail::Json::parse(text), "", &in_file);
  KeyPaths(detail::Json::parse(TaskConfigToJson(TaskConfig{})), "", &in_code);
  std::sort(in_file.begin(), in_file.end());
  std::sort(in_code.begin(), in_code.end());
  CHECK(in_file == in_code);
}

TEST_CASE("Task config sections parse strictly", "[task][config]") {
  const TaskConfig c = ParseTaskConfig(R"({"reward": {"w_d": 2.5}, "intervention": {"enabled": false},
                                           "obs": {"memory": {"window": 20}}})", "x.json");
  CHECK(c.reward.w_d == 2.5);
  CHECK(c.reward.w_p == RewardConfig{}.w_p);
  CHECK_FALSE(c.intervention.enabled);
  CHECK(c.obs.memory.window == 20);
  CHECK_THROWS_WITH(ParseTaskConfig(R"({"reward": {"w_dd": 1}})", "x.json"), Catch::Contains("x.json") && Catch::Contains("w_dd"));
  CHECK_THROWS_WITH(ParseTaskConfig(R"({"reward": {"beta": 2}})", "x.json"), Catch::Contains("/reward/beta"));
  CHECK_THROWS_AS(ParseTaskConfig(R"({"rewards": {}})", "x.json"), Error);
  CHECK_THROWS_AS(ParseRewardConfig(R"({"tau_1": 0.5, "tau_2": 0.8})", "r.json"), Error);
  CHECK(ParseInterventionConfig(R"({"schedule": {"duration": 20}})", "i.json").schedule.duration == 20);
  // The planned escape's map: absent (off), or cells of at least 5 cm (a finer grid is a typo, and huge).
  CHECK(ParseInterventionConfig(R"({"planner": {"cell": 0.25}})", "i.json").planner->cell == 0.25);
  CHECK_FALSE(ParseInterventionConfig(R"({})", "i.json").planner.has_value());
  CHECK_THROWS_WITH(ParseInterventionConfig(R"({"planner": {"cell": 0.001}})", "i.json"),
                    Catch::Contains("i.json") && Catch::Contains("/planner/cell") && Catch::Contains("0.001"));
  CHECK_THROWS_WITH(ParseInterventionConfig(R"({"planner": {"every": 0}})", "i.json"), Catch::Contains("/planner/every"));
  CHECK_THROWS_WITH(ParseInterventionConfig(R"({"planner": {"margin": 100}})", "i.json"),
                    Catch::Contains("/planner/margin") && Catch::Contains("at most 64 cell"));
  CHECK_THROWS_WITH(ParseInterventionConfig(R"({"planner": {"margin": 0.2}})", "i.json"),
                    Catch::Contains("/planner/margin") && Catch::Contains("clearance"));
}

TEST_CASE("ParseEnvConfig reads the sim section beside the task sections, strictly", "[task][config]") {
  const EnvConfig c = ParseEnvConfig(R"({"sim": {"max_steps": 120, "uav": {"radius": 0.25}}, "reward": {"w_d": 2.5},
                                         "safety": {"enabled": true}})", "env.json");
  CHECK(c.sim.max_steps == 120);
  CHECK(c.sim.uav.radius == 0.25);
  CHECK(c.sim.dt == SimConfig{}.dt);
  CHECK(c.task.reward.w_d == 2.5);
  CHECK(c.task.safety.enabled);
  CHECK(TaskConfigToJson(c.task) == TaskConfigToJson(ParseTaskConfig(R"({"reward": {"w_d": 2.5}, "safety": {"enabled": true}})", "t")));
  CHECK(SimConfigToJson(c.sim) == SimConfigToJson(ParseSimConfig(R"({"max_steps": 120, "uav": {"radius": 0.25}})", "s")));
  // Defaults, and every field written back: the text reads to the same config.
  const EnvConfig defaults = ParseEnvConfig("{}", "env.json");
  CHECK(EnvConfigToJson(defaults) == EnvConfigToJson(EnvConfig{}));
  CHECK(EnvConfigToJson(ParseEnvConfig(EnvConfigToJson(c), "again")) == EnvConfigToJson(c));
  const detail::Json written = detail::Json::parse(EnvConfigToJson(c));
  for (const char* key : {"sim", "obs", "reward", "intervention", "safety"}) CHECK(written.contains(key));
  CHECK(written.size() == 5);
  // The sections' own checks, with the source and the JSON pointer.
  CHECK_THROWS_WITH(ParseEnvConfig(R"({"reward": {"w_d": "lots"}})", "config"), Catch::Contains("config: /reward/w_d"));
  CHECK_THROWS_WITH(ParseEnvConfig(R"({"sim": {"bogus": 1}})", "config"), Catch::Contains("/sim/bogus"));
  CHECK_THROWS_WITH(ParseEnvConfig(R"({"sim": {"dt": 7}})", "config"), Catch::Contains("/sim/dt"));
  CHECK_THROWS_WITH(ParseEnvConfig(R"({"curriculum": {}})", "config"),
                    Catch::Contains("/curriculum") && Catch::Contains("unknown key"));
  CHECK_THROWS_WITH(ParseEnvConfig("[1]", "config"), Catch::Contains("config"));
  // LoadEnvConfig names the file.
  const std::string path = std::string(COOPNAV_BINARY_DIR) + "/env_config_test.json";
  WriteFileAtomic(path, R"({"sim": {"start_jitter": 0.5}, "obs": {"history": 4}})");
  const EnvConfig loaded = LoadEnvConfig(path);
  CHECK(loaded.sim.start_jitter == 0.5);
  CHECK(loaded.task.obs.history == 4);
  WriteFileAtomic(path, R"({"obs": {"history": 0}})");
  CHECK_THROWS_WITH(LoadEnvConfig(path), Catch::Contains("env_config_test.json") && Catch::Contains("/obs/history"));
}

TEST_CASE("data/configs/eval/scripted_shipped.json holds the shipped team's intervention and safety sections", "[task][config]") {
  // The scripted bar of docs/results.md flies with exactly the shipped team's execution options.
  const auto scripted = detail::Json::parse(ReadFile(std::string(COOPNAV_SOURCE_DIR) + "/data/configs/eval/scripted_shipped.json"));
  const auto shipped = detail::Json::parse(ReadFile(std::string(COOPNAV_SOURCE_DIR) + "/data/policies/builtin/config.json"));
  CHECK(scripted.size() == 2);
  CHECK(scripted["intervention"] == shipped["intervention"]);
  CHECK(scripted["safety"] == shipped["safety"]);
  const TaskConfig resolved = ParseTaskConfig(scripted.dump(), "scripted_shipped.json");
  CHECK(TaskConfigToJson(resolved) == TaskConfigToJson(TaskConfig{resolved.obs, resolved.reward, ShippedIntervention(), resolved.safety}));
}
