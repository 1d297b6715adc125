// Scenario size limits (ScenarioLimits, the file-size limit, nesting) are enforced before the
// parsed values are used to allocate or to build the world, with a message naming the field.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/env/planning.hpp"
#include "coopnav/env/scenario.hpp"
#include "coopnav/env/world.hpp"
#include "core/json.hpp"
#include "sanitized.hpp"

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
                      Catch::Contains("wide.json: /bounds/max/0: expected a coordinate in [-1000, 1000] m"));
  const std::string wide = R"({"name":"w","type":"basic","bounds":{"min":[-600,0,0],"max":[600,12,3]},"pairs":[)" + kPair + "]}";
  REQUIRE_THROWS_WITH(ParseScenario(wide, "wide.json"), Catch::Contains("wide.json: /bounds/max: extent larger than the limit"));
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

namespace {
// Every numeric leaf of `j` (JSON pointers), in document order.
void NumberPointers(const detail::Json& j, const std::string& at, std::vector<std::string>* out) {
  if (j.is_number()) out->push_back(at);
  if (j.is_object())
    for (const auto& item : j.items()) NumberPointers(item.value(), at + "/" + item.key(), out);
  if (j.is_array())
    for (std::size_t i = 0; i < j.size(); ++i) NumberPointers(j[i], at + "/" + std::to_string(i), out);
}
}  // namespace

TEST_CASE("No finite number in any field of a valid scenario crashes the loader, the world, the LiDAR or A*",
          "[env][scenario][malformed][property]") {
  // A small valid scene with every kind of obstacle and every optional field set.
  const std::string valid = R"({"name":"p","type":"dynamic","bounds":{"min":[0,0,0],"max":[12,12,3]},"max_steps":50,
    "curriculum":{"tau_eta":0.5,"tau_xi":0.5},
    "obstacles":[{"box":{"center":[6,6,1.5],"size":[1,1,3],"yaw":0.3}},
                 {"wall":{"from":[4,1],"to":[4,3],"thickness":0.2,"height":2.5}},
                 {"cylinder":{"center":[8,10],"radius":0.5,"height":2}}],
    "moving_obstacles":[{"size":[0.5,0.5,1],"from":[9,4,1.5],"to":[9,8,1.5],"speed":1}],
    "pairs":[{"starts":[[1,6],[1,9]],"goals":[[11,6],[11,9]]}]})";
  REQUIRE_NOTHROW(ParseScenario(valid, "valid.json"));
  const detail::Json base = detail::Json::parse(valid);
  std::vector<std::string> pointers;
  NumberPointers(base, "", &pointers);
  REQUIRE(pointers.size() == 44);

  // Extremes, values just beyond the limit, tiny magnitudes, then random magnitudes 10^[-320, 308].
  std::vector<double> values = {1.7976931348623157e308, -1.7976931348623157e308, 1e308, -1e308, 1e200, -1e200,
                                1e15, -1e15, 1000.5, -1000.5, 1000, -1000, 999, 1e-300, -1e-300, 4.9e-324, 0.0};
  Rng rng(2113);
  for (int k = 0; k < 8; ++k) values.push_back((rng.Uniform() < 0.5 ? -1 : 1) * std::pow(10.0, rng.Uniform(-320, 308)));

  int refused = 0, accepted = 0;
  for (const std::string& pointer : pointers) {
    for (const double value : values) {
      detail::Json j = base;
      j[detail::Json::json_pointer(pointer)] = value;
      const std::string text = j.dump();
      INFO(pointer << " = " << value);
      try {
        const WorldModel model(ParseScenario(text, "huge.json"), SimConfig{});
        ++accepted;
        WorldState state = model.MakeState();
        for (int variant = 0; variant < 4; ++variant) {
          model.Reset(/*seed=*/3, variant, &state);
          Eigen::MatrixX3d toward_goal(model.num_agents(), 3);
          for (int step = 0; step < 3 && !state.done; ++step) {
            for (int i = 0; i < model.num_agents(); ++i) {
              const Eigen::Vector3d d = state.goal[i] - state.position[i];
              toward_goal.row(i) = d.norm() > 1e-9 ? Eigen::RowVector3d(d.normalized().transpose()) : Eigen::RowVector3d::Zero();
            }
            model.Step(toward_goal, &state);
          }
          REQUIRE(state.lidar_ranges.allFinite());
        }
        const OccupancyGrid grid(model.scenario(), 1.8, 0.3);
        const PairVariant& v = model.variants().front();
        REQUIRE(grid.ShortestPath(v.starts[0], v.goals[0]));
      } catch (const InternalError& e) {
        FAIL("internal error: " << e.what());
      } catch (const Error& e) {
        ++refused;
        const std::string message = e.what();
        CHECK_THAT(message, Catch::StartsWith("huge.json: /"));
        CHECK(message.find('\n') == std::string::npos);
      }
    }
  }
  CHECK(refused > 0);
  CHECK(accepted > 0);
}

namespace {
std::string Number(double x) { return detail::Json(x).dump(); }
std::string Point(double x, double y) { return "[" + Number(x) + "," + Number(y) + "]"; }

// The largest scenario the limits allow, for the validation's cost: a 1000 m arena, 64 agents x
// 256 pairs (starts in a strip along x = 5..251 m, goals along x = 749..995 m), 4096 static
// obstacles (boxes at several yaws, walls, cylinders) and 4096 moving boxes in the middle.
std::string LargestScenario() {
  std::string pairs, obstacles, moving;
  for (int p = 0; p < 256; ++p) {
    std::string starts, goals;
    for (int a = 0; a < 64; ++a) {
      const double y = 5 + 15.5 * a + 3.5 * (p / 64);
      starts += (a ? "," : "") + Point(5 + 3.9 * (p % 64), y);
      goals += (a ? "," : "") + Point(995 - 3.9 * (p % 64), y + 0.5);
    }
    pairs += std::string(p ? "," : "") + "{\"starts\":[" + starts + "],\"goals\":[" + goals + "]}";
  }
  for (int k = 0; k < 4096; ++k) {
    const double x = 300 + 6.25 * (k % 64), y = 5 + 15.5 * (k / 64);
    std::string o;
    if (k % 3 == 0) o = "{\"box\":{\"center\":[" + Number(x) + "," + Number(y) + ",1.5],\"size\":[2,1.5,3],\"yaw\":" + Number(0.1 * (k % 31)) + "}}";
    else if (k % 3 == 1) o = "{\"wall\":{\"from\":" + Point(x - 2, y - 1) + ",\"to\":" + Point(x + 2, y + 1) + "}}";
    else o = "{\"cylinder\":{\"center\":" + Point(x, y) + ",\"radius\":1.2}}";
    obstacles += (k ? "," : "") + o;
    moving += std::string(k ? "," : "") + "{\"size\":[1,1,3],\"from\":[" + Number(x + 3.1) + "," + Number(y + 5) +
              ",1.5],\"to\":[" + Number(x + 3.1) + "," + Number(y + 10) + ",1.5]}";
  }
  return R"({"name":"largest","type":"dynamic","bounds":{"min":[0,0,0],"max":[1000,1000,3]},"obstacles":[)" + obstacles +
         R"(],"moving_obstacles":[)" + moving + R"(],"pairs":[)" + pairs + "]}";
}
}  // namespace

TEST_CASE("The largest scenario within the limits validates in seconds, not hours", "[env][scenario][limits]") {
  // Before issue 21 the occupancy grid evaluated every obstacle at each of its 25e6 cells and A*
  // ran once per agent and pair: hours for this file. Now the grid is filled obstacle by
  // obstacle and one labelling of its free cells answers every path query.
  if (COOPNAV_SANITIZED) {
    WARN("skipped in a sanitized build (about 40 s there); the grid, labelling and sweep code it times is covered by "
         "the oracle tests");
    return;
  }
  const std::string text = LargestScenario();
  const auto t0 = std::chrono::steady_clock::now();
  const Scenario s = ParseScenario(text, "largest.json");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  CHECK(s.num_agents() == 64);
  CHECK(s.pairs.size() == 256);
  CHECK(s.boxes.size() + s.cylinders.size() == 4096);
  CHECK(s.moving.size() == 4096);
  INFO("validation took " << seconds << " s");
  CHECK(seconds < 30);  // about 1 s in Release on the development machine, loaded
}

TEST_CASE("Starts and goals crowded at the edges of many sweeps are refused as too large to validate", "[env][scenario][limits]") {
  // Every start and goal lies 0.36 m outside a slanted edge of the same diagonal sweep: inside the
  // sweep of the box grown by the UAV radius, so each needs the exact distance to each sweep.
  std::string starts, goals, moving;
  for (int a = 0; a < 8; ++a) {
    const double x = 150 + 10 * a;
    starts += (a ? "," : "") + Point(x, x + 40.509);
    goals += (a ? "," : "") + Point(x, x - 40.509);
  }
  for (int m = 0; m < 8; ++m) moving += std::string(m ? "," : "") + R"({"size":[40,40,3],"from":[100,100,1.5],"to":[280,280,1.5]})";
  const std::string text = R"({"name":"edge","type":"dynamic","bounds":{"min":[0,0,0],"max":[300,300,3]},"moving_obstacles":[)" +
                           moving + R"(],"pairs":[{"starts":[)" + starts + "],\"goals\":[" + goals + "]}]}";
  REQUIRE_NOTHROW(ParseScenario(text, "edge.json"));  // 8 x 8 x 2 = 128 exact checks, within the default budget
  ScenarioLimits limits;
  limits.max_sweep_checks = 100;
  REQUIRE_THROWS_WITH(ParseScenario(text, "edge.json", 0.3, limits),
                      Catch::StartsWith("edge.json: /pairs/0/starts/") &&
                          Catch::Contains("too large to validate: more than 100 exact distances"));
}
