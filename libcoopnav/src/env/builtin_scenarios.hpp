// The scenario JSON files compiled into the library (generated source, see cmake/EmbedScenarios.cmake).
#pragma once

#include <vector>

namespace coopnav::detail {

struct BuiltinScenario {
  const char* name;  // file name without .json, e.g. "maze_01"
  const char* json;  // file contents
};

const std::vector<BuiltinScenario>& BuiltinScenarios();

}  // namespace coopnav::detail
