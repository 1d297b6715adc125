#include <catch2/catch.hpp>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/task/config.hpp"

using namespace coopnav;

TEST_CASE("data/configs/task.json holds exactly the code's defaults", "[task][config]") {
  const std::string text = ReadFile(std::string(COOPNAV_SOURCE_DIR) + "/data/configs/task.json");
  const TaskConfig parsed = ParseTaskConfig(text, "task.json");
  CHECK(TaskConfigToJson(parsed) == TaskConfigToJson(TaskConfig{}));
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
  CHECK(ParseInterventionConfig(R"({"duration": 20})", "i.json").duration == 20);
}
