// Small hand-made scenarios for the env tests.
#pragma once

#include <string>

#include "coopnav/env/scenario.hpp"

namespace coopnav::test {

// A 20 x 20 x 3 arena; `obstacles` and `pairs` are JSON array bodies.
inline std::string ArenaJson(const std::string& obstacles, const std::string& pairs,
                             const std::string& moving = "", int max_steps = 500) {
  return R"({"name":"arena","type":"basic","bounds":{"min":[0,0,0],"max":[20,20,3]},"max_steps":)" +
         std::to_string(max_steps) + R"(,"obstacles":[)" + obstacles + "]" +
         (moving.empty() ? "" : R"(,"moving_obstacles":[)" + moving + "]") + R"(,"pairs":[)" + pairs + "]}";
}

inline Scenario Arena(const std::string& obstacles, const std::string& pairs, const std::string& moving = "",
                      int max_steps = 500) {
  return ParseScenario(ArenaJson(obstacles, pairs, moving, max_steps), "arena.json");
}

// One agent from (2, 10) to (18, 10).
inline const char* kOneAgentPair = R"({"starts":[[2,10]],"goals":[[18,10]]})";

}  // namespace coopnav::test
