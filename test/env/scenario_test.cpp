#include <catch2/catch.hpp>

#include <cmath>
#include <set>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/env/lidar.hpp"
#include "coopnav/env/planning.hpp"
#include "coopnav/env/world.hpp"
#include "coopnav/obs/omega.hpp"
#include "core/json.hpp"
#include "support/malformed_corpus.hpp"

using namespace coopnav;

namespace {
const std::string kBadDir = std::string(COOPNAV_SOURCE_DIR) + "/test/data/bad_scenarios/";

// Straight-line goal seeking at full speed, holding altitude (the "greedy" sanity policy).
bool GreedyReachesAll(const WorldModel& model, int variant) {
  WorldState s = model.MakeState();
  model.Reset(1, variant, &s);
  Eigen::MatrixX3d a(model.num_agents(), 3);
  while (!s.done) {
    for (int i = 0; i < model.num_agents(); ++i) {
      Eigen::Vector3d d = s.goal[i] - s.position[i];
      d.z() = 0;
      a.row(i) = d.normalized().transpose();
    }
    model.Step(a, &s);
  }
  return s.AllArrived();
}
}  // namespace

TEST_CASE("Every malformed scenario is rejected with a message naming the field", "[env][scenario][malformed]") {
  coopnav::test::CheckMalformedCorpus(kBadDir, 20, [](const std::string& path) { LoadScenario(path); });
}

TEST_CASE("Unknown scenario names list the built-in ones", "[env][scenario]") {
  REQUIRE_THROWS_WITH(LoadScenario("maze_99"), Catch::Contains("not a built-in scenario") && Catch::Contains("maze_07"));
}

TEST_CASE("The eight built-in scenarios load and have two agents and >= 2 base pairs", "[env][scenario]") {
  const std::vector<std::string> names = BuiltinScenarioNames();
  REQUIRE(names == std::vector<std::string>{"maze_01", "maze_02", "maze_03", "maze_04", "maze_05", "maze_06", "maze_07", "maze_mix"});
  for (const auto& n : names) {
    const Scenario s = LoadScenario(n);
    INFO(n);
    CHECK(s.name == n);
    CHECK(s.num_agents() == 2);
    CHECK(s.pairs.size() >= 2);
    CHECK(s.Variants().size() == 4 * s.pairs.size());
  }
  CHECK(LoadScenario("maze_04").tau_eta == 0.75);
  CHECK(LoadScenario("maze_04").tau_xi == 0.40);
}

TEST_CASE("Pair variants exchange starts/goals and agents", "[env][scenario]") {
  const Scenario s = LoadScenario("maze_01");
  const auto v = s.Variants();
  REQUIRE(v[0].id == "p1/fwd");
  REQUIRE(v[1].id == "p1/rev");
  REQUIRE(v[2].id == "p1/swap");
  REQUIRE(v[3].id == "p1/rev+swap");
  CHECK(v[1].starts[0] == s.pairs[0].goals[0]);
  CHECK(v[1].goals[0] == s.pairs[0].starts[0]);
  CHECK(v[2].starts[0] == s.pairs[0].starts[1]);
  CHECK(v[3].starts[0] == s.pairs[0].goals[1]);
}

TEST_CASE("Every pair variant of every built-in scenario has an A* path", "[env][scenario][astar]") {
  for (const auto& n : BuiltinScenarioNames()) {
    const Scenario s = LoadScenario(n);
    const OccupancyGrid grid(s, 1.8, 0.3);
    for (const auto& v : s.Variants())
      for (std::size_t i = 0; i < v.starts.size(); ++i) {
        INFO(n << " " << v.id << " agent " << i);
        const auto path = grid.ShortestPath(v.starts[i], v.goals[i]);
        REQUIRE(path.has_value());
        CHECK(path->length >= (v.goals[i] - v.starts[i]).norm() - 1e-9);
      }
  }
}

TEST_CASE("A* finds the hand-computed shortest path around a wall", "[env][astar]") {
  const Scenario s = ParseScenario(
      R"({"name":"w","type":"basic","bounds":{"min":[0,0,0],"max":[10,10,3]},"obstacles":[{"wall":{"from":[5,0],"to":[5,6],"thickness":0.2}}],"pairs":[{"starts":[[2,2]],"goals":[[8,2]]}]})",
      "w.json");
  const OccupancyGrid grid(s, 1.8, 0.3, 0.05);
  const auto path = grid.ShortestPath({2, 2}, {8, 2});
  REQUIRE(path);
  // The wall (capped ends) spans x 4.9..5.1, y 0..6.1; inflated by 0.3 it is x 4.6..5.4, y < 6.4.
  // Taut string: (2,2)->(4.6,6.4) = sqrt(2.6^2 + 4.4^2) = 5.111, across 0.8, then 5.111 back down:
  // 11.02 m. An 8-connected grid path is at most ~8% longer (octile metric).
  CHECK(path->length >= 11.02 - 1e-6);
  CHECK(path->length <= 11.02 * 1.08);
}

TEST_CASE("On maze_04..06 the straight-line controller never reaches the goals (the traps are real)", "[env][scenario][traps]") {
  for (const std::string n : {"maze_04", "maze_05", "maze_06"}) {
    const WorldModel model(LoadScenario(n), SimConfig{});
    for (std::size_t b = 0; b < model.scenario().pairs.size(); ++b) {
      INFO(n << " base pair " << b);
      CHECK_FALSE(GreedyReachesAll(model, static_cast<int>(4 * b)));
    }
  }
}

TEST_CASE("maze_07 is 60 x 40 with 3 moving obstacles whose segments cross the A* paths", "[env][scenario]") {
  const Scenario s = LoadScenario("maze_07");
  CHECK((s.bounds_max - s.bounds_min).head<2>().isApprox(Eigen::Vector2d(60, 40)));
  REQUIRE(s.moving.size() == 3);
  const OccupancyGrid grid(s, 1.8, 0.3);
  for (const auto& m : s.moving) {
    CHECK(m.speed == 1.5);
    // Crossing laterally: the segment is perpendicular to the x-directed routes.
    CHECK(std::abs(m.to.x() - m.from.x()) < 1e-9);
    for (const auto& pair : s.pairs)
      for (std::size_t i = 0; i < pair.starts.size(); ++i) {
        const auto path = grid.ShortestPath(pair.starts[i], pair.goals[i]);
        REQUIRE(path);
        bool crosses = false;
        for (const auto& p : path->points) {
          crosses = crosses || (std::abs(p.x() - m.from.x()) < 0.3 && p.y() > std::min(m.from.y(), m.to.y()) &&
                                p.y() < std::max(m.from.y(), m.to.y()));
        }
        CHECK(crosses);
      }
  }
}

TEST_CASE("maze_mix contains dead ends, single walls, narrow entrances, open areas and moving obstacles", "[env][scenario]") {
  const Scenario s = LoadScenario("maze_mix");
  CHECK(s.type == ScenarioType::kTest);
  CHECK(s.moving.size() >= 1);
  const RayCaster caster(s, LidarConfig{});
  std::vector<float> r(500), sec(8);
  // Structure types from omega (S6) over a grid of free points.
  double best_dead = 0, best_wall = 0, best_narrow = 0, best_open = 0;
  for (double x = 0.5; x < 30; x += 0.5)
    for (double y = 0.5; y < 30; y += 0.5) {
      if (StaticDistance2D(s, {x, y}, 1.8) <= 0.35) continue;
      caster.CastRays({x, y, 1.9}, 0, DynamicScene{}, r.data());
      caster.Sectors(r.data(), sec.data());
      const Omega w = ComputeOmega(SectorReadings(Eigen::Map<const SectorReadings>(sec.data())));
      best_dead = std::max(best_dead, w[0]);
      best_wall = std::max(best_wall, w[1]);
      best_narrow = std::max(best_narrow, w[2]);
      best_open = std::max(best_open, w[3]);
    }
  CHECK(best_dead >= 0.6);
  CHECK(best_wall >= 0.75);
  CHECK(best_narrow >= 0.6);
  CHECK(best_open == 1.0);
}

TEST_CASE("Scenario pools expand generated:<type>:<a>-<b>, and a generated name loads by name", "[env][scenario][generator]") {
  CHECK(ExpandScenarioPool("maze_05") == std::vector<std::string>{"maze_05"});
  CHECK(ExpandScenarioPool("some/file.json") == std::vector<std::string>{"some/file.json"});
  CHECK(ExpandScenarioPool("generated:basic:007") == std::vector<std::string>{"generated:basic:7"});
  CHECK(ExpandScenarioPool("generated:dynamic:3-5") ==
        std::vector<std::string>{"generated:dynamic:3", "generated:dynamic:4", "generated:dynamic:5"});
  for (const char* bad : {"generated:", "generated:basic", "generated:maze:1", "generated:basic:x", "generated:basic:-1",
                          "generated:basic:5-3", "generated:basic:1-20000", "generated:basic:1-2-3"}) {
    INFO(bad);
    CHECK_THROWS_AS(ExpandScenarioPool(bad), Error);
  }
  const Scenario s = LoadScenario("generated:local_optima:4");
  CHECK(s.name == "generated:local_optima:4");
  CHECK(s.source == s.name);
  CHECK(s.type == ScenarioType::kLocalOptima);
  CHECK(LoadScenario("generated:local_optima:4").boxes.size() == s.boxes.size());
  CHECK_THROWS_WITH(LoadScenario("generated:local_optima:1-3"), Catch::Contains("pool"));
}
