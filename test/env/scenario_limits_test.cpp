// Scenario size limits (ScenarioLimits, the file-size limit, nesting) are enforced before the
// parsed values are used to allocate or to build the world, with a message naming the field.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/env/scenario.hpp"

using namespace coopnav;
namespace fs = std::filesystem;

namespace {
std::string Repeat(const std::string& item, int n) {
  std::string s;
  for (int i = 0; i < n; ++i) s += (i ? "," : "") + item;
  return s;
}
std::string Scene(const std::string& obstacles, const std::string& moving, const std::string& pairs,
                  const std::string& max = "[12,12,3]") {
  return R"({"name":"big","type":"basic","bounds":{"min":[0,0,0],"max":)" + max + R"(},"obstacles":[)" + obstacles +
         R"(],"moving_obstacles":[)" + moving + R"(],"pairs":[)" + pairs + "]}";
}
const std::string kPair = R"({"starts":[[2,3],[2,9]],"goals":[[10,3],[10,9]]})";
}  // namespace

TEST_CASE("Scenario limits on agents, obstacles and pairs are enforced", "[env][scenario][malformed]") {
  const std::string box = R"({"box":{"center":[6,6,1.5],"size":[0.1,0.1,0.1]}})";
  const std::string mover = R"({"size":[0.1,0.1,0.1],"from":[6,6,1],"to":[6,7,1]})";
  REQUIRE_NOTHROW(ParseScenario(Scene(box, "", kPair), "ok.json"));
  REQUIRE_THROWS_WITH(ParseScenario(Scene(Repeat(box, 4097), "", kPair), "many.json"),
                      Catch::Contains("many.json: /obstacles: more than 4096 obstacles"));
  REQUIRE_THROWS_WITH(ParseScenario(Scene("", Repeat(mover, 4097), kPair), "many.json"),
                      Catch::Contains("many.json: /moving_obstacles: more than 4096 moving obstacles"));
  REQUIRE_THROWS_WITH(ParseScenario(Scene("", "", Repeat(kPair, 257)), "many.json"),
                      Catch::Contains("many.json: /pairs: more than 256 pairs"));
  const std::string many_agents = "{\"starts\":[" + Repeat("[2,3]", 65) + "],\"goals\":[" + Repeat("[10,3]", 65) + "]}";
  REQUIRE_THROWS_WITH(ParseScenario(Scene("", "", many_agents), "many.json"),
                      Catch::Contains("many.json: /pairs/0/starts: more than 64 agents"));
  REQUIRE_THROWS_WITH(ParseScenario(Scene("", "", kPair, "[1e6,12,3]"), "wide.json"),
                      Catch::Contains("wide.json: /bounds/max: extent larger than the limit"));
}

TEST_CASE("A scenario nested 10^5 deep or larger than the file limit is refused", "[env][scenario][malformed]") {
  const std::string deep = "{\"name\":" + std::string(100000, '[') + std::string(100000, ']') + "}";
  REQUIRE_THROWS_WITH(ParseScenario(deep, "deep.json"), Catch::Contains("deep.json") && Catch::Contains("nesting deeper than"));
  const std::string d = std::string(COOPNAV_BINARY_DIR) + "/test_runs/scenario_limits";
  fs::create_directories(d);
  const std::string path = d + "/oversized.json";
  { std::ofstream out(path, std::ios::binary | std::ios::trunc); out << "{"; }
  fs::resize_file(path, kMaxTextFileBytes + 1);
  REQUIRE_THROWS_WITH(LoadScenario(path), Catch::Contains("oversized.json") && Catch::Contains("larger than the limit"));
  fs::remove(path);
}
