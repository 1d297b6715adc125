#include <catch2/catch.hpp>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/env/config.hpp"
#include "coopnav/env/generator.hpp"
#include "coopnav/env/planning.hpp"

using namespace coopnav;

namespace {

constexpr int kSeeds = 200;  // issue 20: 200 seeds of each type
const ScenarioType kTypes[] = {ScenarioType::kBasic, ScenarioType::kLocalOptima, ScenarioType::kDynamic,
                               ScenarioType::kTest};

struct Generated {
  std::string json;
  Scenario scenario;  // ParseScenario(json)
};

// kSeeds generated mazes of `type` (default options), each parsed and validated once; shared by
// the test cases below so that the file stays fast.
const std::vector<Generated>& Corpus(ScenarioType type) {
  static std::map<ScenarioType, std::vector<Generated>> cache;
  auto& out = cache[type];
  if (out.empty()) {
    for (int seed = 0; seed < kSeeds; ++seed) {
      std::string json = GenerateScenarioJson(type, seed);
      Scenario s = ParseScenario(json, "generated_test.json");
      out.push_back({std::move(json), std::move(s)});
    }
  }
  return out;
}

bool SameScenario(const Scenario& a, const Scenario& b) {
  if (a.name != b.name || a.type != b.type || a.bounds_min != b.bounds_min || a.bounds_max != b.bounds_max ||
      a.max_steps != b.max_steps || a.tau_eta != b.tau_eta || a.tau_xi != b.tau_xi)
    return false;
  if (a.boxes.size() != b.boxes.size() || a.cylinders.size() != b.cylinders.size() || a.moving.size() != b.moving.size() ||
      a.pairs.size() != b.pairs.size())
    return false;
  for (std::size_t i = 0; i < a.boxes.size(); ++i)
    if (a.boxes[i].center != b.boxes[i].center || a.boxes[i].size != b.boxes[i].size || a.boxes[i].yaw != b.boxes[i].yaw) return false;
  for (std::size_t i = 0; i < a.cylinders.size(); ++i)
    if (a.cylinders[i].center != b.cylinders[i].center || a.cylinders[i].radius != b.cylinders[i].radius ||
        a.cylinders[i].height != b.cylinders[i].height)
      return false;
  for (std::size_t i = 0; i < a.moving.size(); ++i)
    if (a.moving[i].size != b.moving[i].size || a.moving[i].from != b.moving[i].from || a.moving[i].to != b.moving[i].to ||
        a.moving[i].speed != b.moving[i].speed)
      return false;
  for (std::size_t i = 0; i < a.pairs.size(); ++i)
    if (a.pairs[i].id != b.pairs[i].id || a.pairs[i].starts != b.pairs[i].starts || a.pairs[i].goals != b.pairs[i].goals) return false;
  return true;
}

// Distance travelled from p along unit direction d until the static scene (obstacles only, not
// the bounds) is within 1 cm; infinity if the ray leaves through the bounds first or passes
// `max_range`. Sphere tracing on StaticDistance2D.
double RayToObstacle(const Scenario& s, const Eigen::Vector2d& p, const Eigen::Vector2d& d, double max_range) {
  double t = 0;
  while (t < max_range) {
    const Eigen::Vector2d q = p + t * d;
    const Eigen::Vector2d lo = s.bounds_min.head<2>(), hi = s.bounds_max.head<2>();
    const double to_bounds = std::min({q.x() - lo.x(), hi.x() - q.x(), q.y() - lo.y(), hi.y() - q.y()});
    const double dist = StaticDistance2D(s, q, 1.8);
    if (dist < 0.01) return to_bounds < 0.05 ? INFINITY : t;
    t += std::max(dist, 0.005);
  }
  return INFINITY;
}

// A goal-seeking UAV on the straight segment start -> goal runs into a pocket: the first
// obstacle on the segment is a wall with obstacles close on both sides just before the contact
// point (the concave side of a U or V faces the start), and the contact lies well outside the
// arrival radius of the goal.
bool StraightRouteEndsInPocket(const Scenario& s, const Eigen::Vector2d& start, const Eigen::Vector2d& goal) {
  const double length = (goal - start).norm();
  const Eigen::Vector2d u = (goal - start) / length, n(-u.y(), u.x());
  const double hit = RayToObstacle(s, start, u, length);
  if (!(hit < length - UavConfig{}.r_goal - 0.5)) return false;
  const Eigen::Vector2d before = start + (hit - 0.3) * u;
  return RayToObstacle(s, before, n, 6.5) < 6.5 && RayToObstacle(s, before, -n, 6.5) < 6.5;
}

bool PolylineCrossesSegment(const std::vector<Eigen::Vector2d>& path, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  auto cross = [](const Eigen::Vector2d& x, const Eigen::Vector2d& y) { return x.x() * y.y() - x.y() * y.x(); };
  for (std::size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector2d p = path[i - 1], q = path[i];
    const double d1 = cross(q - p, a - p), d2 = cross(q - p, b - p), d3 = cross(b - a, p - a), d4 = cross(b - a, q - a);
    if ((d1 > 0) != (d2 > 0) && (d3 > 0) != (d4 > 0)) return true;
  }
  return false;
}

double PointSegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

}  // namespace

TEST_CASE("ParseScenarioType reads the four JSON type names and rejects others", "[env][generator]") {
  for (ScenarioType t : kTypes) CHECK(ParseScenarioType(ToString(t)) == t);
  CHECK_THROWS_AS(ParseScenarioType("maze"), Error);
  CHECK_THROWS_WITH(ParseScenarioType("Basic"), Catch::Contains("unknown scenario type \"Basic\""));
}

TEST_CASE("GenerateScenario: the same seed gives byte-identical JSON and the same scenario", "[env][generator]") {
  for (ScenarioType t : kTypes) {
    INFO(ToString(t));
    const std::string a = GenerateScenarioJson(t, 11);
    CHECK(GenerateScenarioJson(t, 11) == a);
    CHECK(SameScenario(GenerateScenario(t, 11), ParseScenario(a, "x.json")));
    // The type picks its own stream: the same seed gives different mazes per type.
    CHECK(a != GenerateScenarioJson(t == ScenarioType::kBasic ? ScenarioType::kTest : ScenarioType::kBasic, 11));
  }
}

TEST_CASE("GenerateScenario: different seeds give different layouts", "[env][generator]") {
  for (ScenarioType t : kTypes) {
    const auto& corpus = Corpus(t);
    for (int seed = 1; seed < kSeeds; ++seed) {
      INFO(ToString(t) << " seed " << seed);
      const Scenario& a = corpus[seed - 1].scenario;
      const Scenario& b = corpus[seed].scenario;
      CHECK(a.name != b.name);
      // Not just the name: the start positions and the obstacles differ.
      CHECK(a.pairs.front().starts != b.pairs.front().starts);
      const bool same_boxes = a.boxes.size() == b.boxes.size() &&
                              (a.boxes.empty() || a.boxes.front().center == b.boxes.front().center);
      CHECK_FALSE(same_boxes);
    }
  }
}

TEST_CASE("Every generated maze of every type validates, round-trips and looks like its family", "[env][generator]") {
  for (ScenarioType t : kTypes) {
    const auto& corpus = Corpus(t);
    for (int seed = 0; seed < kSeeds; ++seed) {
      INFO(ToString(t) << " seed " << seed);
      const Scenario& s = corpus[seed].scenario;
      CHECK(s.type == t);
      CHECK(s.name == "gen_" + std::string(ToString(t)) + "_" + std::to_string(seed));
      CHECK(s.bounds_max.head<2>() == FamilySize(t));
      CHECK(s.bounds_max.z() == 3.0);
      CHECK(s.num_agents() == 2);
      CHECK(s.pairs.size() == 2);
      CHECK(s.Variants().size() == 8);
      // Round trip: the library's own Scenario is the parsed file.
      if (seed % 10 == 0) CHECK(SameScenario(GenerateScenario(t, seed), s));
      const int statics = static_cast<int>(s.boxes.size() + s.cylinders.size());
      switch (t) {
        case ScenarioType::kBasic:
          CHECK(s.moving.empty());
          CHECK(statics >= 2);
          CHECK(s.max_steps == 500);
          break;
        case ScenarioType::kLocalOptima:
          CHECK(s.moving.empty());
          CHECK(statics >= 2);  // at least one pocket of two or three walls (20 x 20 m fits 1-4)
          CHECK(s.tau_eta == 0.75);
          CHECK(s.tau_xi == 0.40);
          break;
        case ScenarioType::kDynamic:
          CHECK(s.moving.size() >= 2);
          CHECK(s.moving.size() <= 4);
          CHECK(s.max_steps == 700);
          break;
        case ScenarioType::kTest:
          CHECK(s.moving.size() >= 1);
          CHECK(s.moving.size() <= 2);
          CHECK(s.cylinders.size() >= 1);
          CHECK(s.max_steps == 600);
          break;
      }
    }
  }
}

TEST_CASE("Generator options out of range are errors that name the option", "[env][generator]") {
  auto with = [](auto change) {
    GeneratorOptions o;
    change(o);
    return o;
  };
  const ScenarioType t = ScenarioType::kBasic;
  CHECK_THROWS_WITH(GenerateScenario(t, 1, with([](auto& o) { o.size = Eigen::Vector2d(9.9, 30); })), Catch::Contains("size"));
  CHECK_THROWS_WITH(GenerateScenario(t, 1, with([](auto& o) { o.size = Eigen::Vector2d(30, 201); })), Catch::Contains("size"));
  CHECK_THROWS_AS(GenerateScenario(t, 1, with([](auto& o) { o.size = Eigen::Vector2d(NAN, 30); })), Error);
  CHECK_THROWS_WITH(GenerateScenario(t, 1, with([](auto& o) { o.agents = 0; })), Catch::Contains("agents"));
  CHECK_THROWS_WITH(GenerateScenario(t, 1, with([](auto& o) { o.agents = 9; })), Catch::Contains("agents"));
  CHECK_THROWS_WITH(GenerateScenario(t, 1, with([](auto& o) { o.pairs = 0; })), Catch::Contains("pairs"));
  CHECK_THROWS_WITH(GenerateScenarioJson(t, 1, with([](auto& o) { o.pairs = 17; })), Catch::Contains("pairs"));
  CHECK_THROWS_WITH(GenerateScenario(t, 1, with([](auto& o) { o.uav_radius = 0; })), Catch::Contains("uav_radius"));
  // Too small for the agents: 8 agents 1.5 m apart need a 15.5 m side.
  CHECK_THROWS_WITH(GenerateScenario(t, 1, with([](auto& o) {
                      o.size = Eigen::Vector2d(12, 40);
                      o.agents = 8;
                    })),
                    Catch::Contains("too small for 8 agents"));
}

TEST_CASE("Generator options: size, agents and pairs are honoured", "[env][generator]") {
  for (ScenarioType t : kTypes) {
    INFO(ToString(t));
    GeneratorOptions o;
    o.size = Eigen::Vector2d(44, 24);
    o.agents = 3;
    o.pairs = 3;
    const Scenario s = GenerateScenario(t, 5, o);
    CHECK(s.bounds_max == Eigen::Vector3d(44, 24, 3));
    CHECK(s.num_agents() == 3);
    CHECK(s.pairs.size() == 3);
    CHECK(s.name == "gen_" + std::string(ToString(t)) + "_5_44x24_a3_p3");
    for (const auto& p : s.pairs)
      for (const auto& q : p.starts) CHECK((q.x() < 44 && q.y() < 24));
  }
  // The smallest arena of each family works; below it the error says what the family needs.
  const std::map<ScenarioType, double> min_side = {{ScenarioType::kBasic, 10.0}, {ScenarioType::kLocalOptima, 12.0},
                                                   {ScenarioType::kDynamic, 12.0}, {ScenarioType::kTest, 16.0}};
  for (const auto& [t, side] : min_side) {
    INFO(ToString(t));
    GeneratorOptions small;
    small.size = Eigen::Vector2d(side, side);
    for (int seed = 0; seed < 3; ++seed) CHECK(GenerateScenario(t, seed, small).bounds_max == Eigen::Vector3d(side, side, 3));
    small.size = Eigen::Vector2d(side - 0.5, 40);
    if (side > 10.0) CHECK_THROWS_WITH(GenerateScenario(t, 0, small), Catch::Contains("too small for a " + std::string(ToString(t))));
  }
}

// In the built-in 20 x 20 m arena a second pair's route is sometimes blocked by the back of the
// first pair's pocket instead of a pocket of its own (the generator accepts any blocked route;
// test/task/generator_greedy_test.cpp checks that greedy flight fails on every variant).
TEST_CASE("local_optima: in every maze some agent's straight route runs into a pocket", "[env][generator]") {
  int pairs = 0, in_pocket = 0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    const Scenario& s = Corpus(ScenarioType::kLocalOptima)[seed].scenario;
    int here = 0;
    for (const auto& pair : s.pairs) {
      bool trapped = false;
      for (std::size_t i = 0; i < pair.starts.size(); ++i) trapped = trapped || StraightRouteEndsInPocket(s, pair.starts[i], pair.goals[i]);
      here += trapped;
    }
    INFO("seed " << seed);
    CHECK(here >= 1);
    pairs += static_cast<int>(s.pairs.size());
    in_pocket += here;
  }
  CHECK(in_pocket >= 0.75 * pairs);
}

TEST_CASE("dynamic: every moving box sweeps across an A* path, clear of the bounds, starts and goals", "[env][generator]") {
  const double radius = UavConfig{}.radius;
  for (ScenarioType t : {ScenarioType::kDynamic, ScenarioType::kTest}) {
    for (int seed = 0; seed < kSeeds; ++seed) {
      const Scenario& s = Corpus(t)[seed].scenario;
      const OccupancyGrid grid(s, UavConfig{}.takeoff_z, radius);
      std::vector<std::vector<Eigen::Vector2d>> paths;
      for (const auto& p : s.pairs)
        for (std::size_t i = 0; i < p.starts.size(); ++i) paths.push_back(grid.ShortestPath(p.starts[i], p.goals[i])->points);
      for (std::size_t m = 0; m < s.moving.size(); ++m) {
        INFO(ToString(t) << " seed " << seed << " moving " << m);
        const MovingObstacle& mo = s.moving[m];
        const Eigen::Vector2d a = mo.from.head<2>(), b = mo.to.head<2>();
        const double half = 0.5 * mo.size.head<2>().maxCoeff();
        CHECK(mo.speed >= 1.0);
        CHECK(mo.speed <= 2.0);
        CHECK(mo.size.x() >= 1.0);
        CHECK(mo.size.x() <= 1.5);
        CHECK((b - a).norm() >= 6.0 - 1e-9);
        CHECK((b - a).norm() <= 14.0 + 1e-9);
        for (const Eigen::Vector2d& e : {a, b}) {
          CHECK(e.x() - half > 0);
          CHECK(e.y() - half > 0);
          CHECK(s.bounds_max.x() - e.x() - half > 0);
          CHECK(s.bounds_max.y() - e.y() - half > 0);
        }
        bool crosses = false;
        for (const auto& path : paths) crosses = crosses || PolylineCrossesSegment(path, a, b);
        CHECK(crosses);
        // The box's footprint anywhere on its sweep stays clear of every start and goal.
        for (const auto& p : s.pairs)
          for (std::size_t i = 0; i < p.starts.size(); ++i) {
            CHECK(PointSegmentDistance(p.starts[i], a, b) > half * std::sqrt(2.0) + radius);
            CHECK(PointSegmentDistance(p.goals[i], a, b) > half * std::sqrt(2.0) + radius);
          }
      }
    }
  }
}

TEST_CASE("GenerateScenario does not retry without bound: few attempts per maze", "[env][generator]") {
  // The attempt that succeeded is in the file's description ("attempt K"); a recipe that keeps failing
  // its own checks shows here, without timing anything (speed belongs to benchmarks).
  for (ScenarioType t : kTypes) {
    int total = 0;
    for (int seed = 100; seed < 120; ++seed) {
      const std::string d = GenerateScenarioJson(t, seed);
      const std::size_t at = d.find("attempt ");
      REQUIRE(at != std::string::npos);
      total += std::stoi(d.substr(at + 8));
    }
    INFO(ToString(t) << ": " << total << " failed attempts over 20 seeds");
    CHECK(total < 20 * 10);
  }
}
