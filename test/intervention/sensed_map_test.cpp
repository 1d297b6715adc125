#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "coopnav/core/rng.hpp"
#include "coopnav/task/config.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/policy.hpp"
#include "coopnav/intervention/planned_escape.hpp"

using namespace coopnav;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kRays = 500;
constexpr double kRange = 12.0;

struct Segment {
  Eigen::Vector2d a, b;
};

// Exact ranges of kRays rays from `p` to the segments, kRange where a ray hits none.
std::vector<float> Scan(const Eigen::Vector2d& p, const std::vector<Segment>& segments) {
  std::vector<float> ranges(kRays, static_cast<float>(kRange));
  for (int i = 0; i < kRays; ++i) {
    const double angle = 2 * kPi * i / kRays;
    const Eigen::Vector2d d(std::cos(angle), std::sin(angle));
    double best = kRange;
    for (const Segment& s : segments) {
      // p + t d = a + u (b - a), t >= 0, u in [0, 1].
      const Eigen::Vector2d e = s.b - s.a, w = s.a - p;
      const double den = d.x() * (-e.y()) - d.y() * (-e.x());
      if (std::abs(den) < 1e-12) continue;
      const double t = (w.x() * (-e.y()) - w.y() * (-e.x())) / den;
      const double u = (d.x() * w.y() - d.y() * w.x()) / den;
      if (t >= 0 && u >= 0 && u <= 1) best = std::min(best, t);
    }
    ranges[i] = static_cast<float>(best);
  }
  return ranges;
}

PlannerConfig PlanConfig() { return PlannerConfig{}; }  // the 0.25 m cell of the shipped planner

// A sensed map and the planner on it, as the planned escape keeps them per agent.
struct PlannedMap {
  PlannedMap(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, const PlannerConfig& c)
      : map(lo, hi, c.cell), planner(map, c) {}
  void Integrate(const Eigen::Vector2d& p, const float* ranges, int n, double range,
                 const std::vector<Eigen::Vector2d>& skip = {}, double skip_radius = 0.0) {
    map.Integrate(p, ranges, n, range, skip, skip_radius);
  }
  std::optional<double> PlanBearing(const Eigen::Vector2d& p, const Eigen::Vector2d& goal, const float* ranges, int n,
                                    double range, bool replan = false) {
    return planner.PlanBearing(&map, p, goal, ranges, n, range, replan);
  }
  void Reset() {
    map.Reset();
    planner.Reset();
  }
  bool Occupied(const Eigen::Vector2d& p) const { return map.Occupied(p); }
  int num_occupied() const { return map.num_occupied(); }
  const std::vector<Eigen::Vector2d>& path() const { return planner.path(); }

  SensedMap map;
  MapPlanner planner;
};

PlannedMap MapOf(const PlannerConfig& c) { return PlannedMap({-10.0, -10.0}, {10.0, 10.0}, c); }

}  // namespace

TEST_CASE("SensedMap: a scan's returns mark their cells, rays without a return mark none", "[intervention][sensed_map]") {
  PlannedMap map = MapOf(PlanConfig());
  const Eigen::Vector2d p(0.0, 0.0);
  // A wall 4 m long 3 m east: its 16 cells (and a neighbour where a return falls on a cell edge).
  map.Integrate(p, Scan(p, {{{3.0, -2.0}, {3.0, 2.0}}}).data(), kRays, kRange);
  CHECK(map.num_occupied() >= 16);
  CHECK(map.num_occupied() <= 34);
  // The returns lie on x = 3, a cell edge: each lands in the cell on one side or the other.
  for (double y = -1.9; y <= 1.9; y += 0.25) CHECK((map.Occupied({2.9, y}) || map.Occupied({3.1, y})));
  CHECK_FALSE(map.Occupied({2.0, 0.0}));
  CHECK_FALSE(map.Occupied({3.0, 3.0}));  // beyond the wall's end: no return
  CHECK_FALSE(map.Occupied({-3.0, 0.0}));
  map.Reset();
  CHECK(map.num_occupied() == 0);
  CHECK_FALSE((map.Occupied({2.9, 0.1}) || map.Occupied({3.1, 0.1})));
}

TEST_CASE("SensedMap: a wall seen at a grazing angle has no gaps, the plan goes round its open end", "[intervention][sensed_map]") {
  // maze_02's first wall (x = 6.9..7.1 from y = 0.1 to 13) seen from 1 m beside it: its far end
  // returns lie up to a metre apart. Goal beyond the wall, nearer its closed south end.
  PlannedMap map({0.0, 0.0}, {20.0, 20.0}, PlanConfig());
  const Eigen::Vector2d p(8.125, 10.0), goal(2.0, 3.0);
  // The wall's face and end, and the arena's south boundary 0.1 m beyond the wall's end.
  const std::vector<float> ranges =
      Scan(p, {{{7.1, 0.1}, {7.1, 13.0}}, {{6.9, 13.0}, {7.1, 13.0}}, {{0.0, 0.0}, {20.0, 0.0}}});
  map.Integrate(p, ranges.data(), kRays, kRange);
  // From the farthest return (rays 0.72 degrees apart meet the face 1.2 m apart there) to the end.
  double far_end = 13.0;
  for (int i = 0; i < kRays; ++i)
    if (std::abs(p.x() + ranges[i] * std::cos(2 * kPi * i / kRays) - 7.1) < 1e-6)  // a return on the face
      far_end = std::min(far_end, p.y() + ranges[i] * std::sin(2 * kPi * i / kRays));
  REQUIRE(far_end < 1.5);
  for (double y = far_end; y < 12.9; y += 0.1) {
    INFO("y " << y);
    CHECK((map.Occupied({7.05, y}) || map.Occupied({7.15, y})));
  }
  const auto bearing = map.PlanBearing(p, goal, ranges.data(), kRays, kRange);
  REQUIRE(bearing.has_value());
  CHECK(*bearing > 0.5);  // north, round the open end at y = 13, not west into the wall
  CHECK(*bearing < 2.0);
  for (const Eigen::Vector2d& q : map.path())
    if (std::abs(q.x() - 7.0) < 0.2) CHECK(q.y() > 13.0);
}

TEST_CASE("SensedMap: the planned escape flies round the end of a wall across the way, open ground straight",
          "[intervention][sensed_map]") {
  const Eigen::Vector2d p(0.0, 0.0), goal(6.0, 0.0);
  const std::vector<float> open = Scan(p, {});
  SECTION("open ground: the goal's bearing") {
    PlannedMap map = MapOf(PlanConfig());
    map.Integrate(p, open.data(), kRays, kRange);
    const auto bearing = map.PlanBearing(p, goal, open.data(), kRays, kRange);
    REQUIRE(bearing.has_value());
    CHECK(std::abs(*bearing) < 0.1);  // a cell centre 0.125 m off the line, 2 m ahead
    CHECK(map.path().size() >= 24);
  }
  for (const double side : {1.0, -1.0}) {
    DYNAMIC_SECTION("a wall 3 m east with its open end on side " << side) {
      // From y = -6 side to y = 1.5 side: the way round is past (3, 1.5 side).
      const std::vector<Segment> wall = {{{3.0, -6.0 * side}, {3.0, 1.5 * side}}};
      const std::vector<float> ranges = Scan(p, wall);
      PlannedMap map = MapOf(PlanConfig());
      map.Integrate(p, ranges.data(), kRays, kRange);
      const auto bearing = map.PlanBearing(p, goal, ranges.data(), kRays, kRange);
      REQUIRE(bearing.has_value());
      // Towards the open end: past the corner's bearing, short of straight across.
      CHECK(*bearing * side > std::atan2(1.5, 3.0));
      CHECK(*bearing * side < kPi / 2);
      // The path keeps off the wall and passes its end.
      bool passed = false;
      for (const Eigen::Vector2d& q : map.path()) {
        CHECK_FALSE(map.Occupied(q));
        if (std::abs(q.x() - 3.0) < 0.2) {
          CHECK(q.y() * side > 1.5 + 0.3);
          passed = true;
        }
      }
      CHECK(passed);
    }
  }
}

TEST_CASE("SensedMap: a UAV its returns enclose has no path, the way through a door is found", "[intervention][sensed_map]") {
  const Eigen::Vector2d p(0.0, 0.0), goal(6.0, 0.0);
  SECTION("enclosed") {
    std::vector<Segment> ring;
    for (int k = 0; k < 24; ++k) {
      const double a = 2 * kPi * k / 24, b = 2 * kPi * (k + 1) / 24;
      ring.push_back({{2.0 * std::cos(a), 2.0 * std::sin(a)}, {2.0 * std::cos(b), 2.0 * std::sin(b)}});
    }
    const std::vector<float> ranges = Scan(p, ring);
    PlannedMap map = MapOf(PlanConfig());
    map.Integrate(p, ranges.data(), kRays, kRange);
    CHECK_FALSE(map.PlanBearing(p, goal, ranges.data(), kRays, kRange).has_value());
    CHECK(map.path().empty());
  }
  SECTION("a 1.2 m door in a wall across the arena, off the straight line") {
    // Wall x = 3 from y = -10 to 10 with a door from y = 1.0 to 2.2.
    const std::vector<Segment> wall = {{{3.0, -10.0}, {3.0, 1.0}}, {{3.0, 2.2}, {3.0, 10.0}}};
    const std::vector<float> ranges = Scan(p, wall);
    PlannedMap map = MapOf(PlanConfig());
    map.Integrate(p, ranges.data(), kRays, kRange);
    const auto bearing = map.PlanBearing(p, goal, ranges.data(), kRays, kRange);
    REQUIRE(bearing.has_value());
    CHECK(*bearing > 0.1);
    // Every path cell at the wall's line lies in the door.
    int at_wall = 0;
    for (const Eigen::Vector2d& q : map.path()) {
      if (std::abs(q.x() - 3.0) >= 0.2) continue;
      ++at_wall;
      CHECK(q.y() > 1.0);
      CHECK(q.y() < 2.2);
    }
    CHECK(at_wall > 0);
  }
}

TEST_CASE("SensedMap forgets a return the current scan sees through, keeps the ones it sees", "[intervention][sensed_map]") {
  const Eigen::Vector2d p(0.0, 0.0), goal(6.0, 0.0);
  PlannedMap map = MapOf(PlanConfig());
  // A box face 3 m east (a moving obstacle), and a wall 5 m north.
  const Segment box{{3.1, -0.5}, {3.1, 0.5}}, wall{{-4.0, 5.1}, {4.0, 5.1}};
  const std::vector<float> first = Scan(p, {box, wall});
  map.Integrate(p, first.data(), kRays, kRange);
  REQUIRE(map.Occupied({3.1, 0.1}));
  REQUIRE(map.Occupied({0.1, 5.1}));
  // The box has gone: the next scan reads through its cells.
  const std::vector<float> second = Scan(p, {wall});
  map.Integrate(p, second.data(), kRays, kRange);
  CHECK(map.Occupied({3.1, 0.1}));  // integrating marks, only a plan clears
  const auto bearing = map.PlanBearing(p, goal, second.data(), kRays, kRange);
  REQUIRE(bearing.has_value());
  CHECK_FALSE(map.Occupied({3.1, 0.1}));
  CHECK(map.Occupied({0.1, 5.1}));
  CHECK(std::abs(*bearing) < 0.1);
  // Out of the current scan's sight (behind the wall, seen before from elsewhere) a return stays:
  // seen from q, then the scan from p (where the wall hides it) is the current one.
  const Eigen::Vector2d q(0.0, 7.0);
  map.Integrate(q, Scan(q, {wall, {{-1.0, 8.1}, {1.0, 8.1}}}).data(), kRays, kRange);
  REQUIRE(map.Occupied({0.1, 8.1}));
  map.Integrate(p, second.data(), kRays, kRange);
  map.PlanBearing(p, goal, second.data(), kRays, kRange, /*replan=*/true);
  CHECK(map.Occupied({0.1, 8.1}));
  // ... while one in sight that the scan reads through is cleared (the box's cell above).
  CHECK_FALSE(map.Occupied({3.1, 0.1}));
}

TEST_CASE("SensedMap follows its path between replans and replans every `every` steps", "[intervention][sensed_map]") {
  PlannerConfig c = PlanConfig();
  c.every = 3;
  const Eigen::Vector2d p(0.0, 0.0), goal(6.0, 0.0);
  const std::vector<float> open = Scan(p, {});
  PlannedMap map = MapOf(c);
  map.Integrate(p, open.data(), kRays, kRange);
  REQUIRE(map.PlanBearing(p, goal, open.data(), kRays, kRange));
  const std::vector<Eigen::Vector2d> planned = map.path();
  // A wall appears across the way: the stored path is followed until the replan.
  const std::vector<float> walled = Scan(p, {{{3.0, -6.0}, {3.0, 1.5}}});
  map.Integrate(p, walled.data(), kRays, kRange);
  map.PlanBearing(p, goal, walled.data(), kRays, kRange);
  CHECK(map.path() == planned);
  map.PlanBearing(p, goal, walled.data(), kRays, kRange);
  CHECK(map.path() == planned);
  const auto bearing = map.PlanBearing(p, goal, walled.data(), kRays, kRange);
  CHECK(map.path() != planned);
  REQUIRE(bearing.has_value());
  CHECK(*bearing > std::atan2(1.5, 3.0));
}

TEST_CASE("NavEnv: a planner builds each agent's map from its scans, the planned escape gets greedy through maze_02 sooner", "[intervention][sensed_map]") {
  TaskConfig task;
  task.intervention.diagnosis.stall = true;
  task.intervention.schedule.sight_beyond_range = true;
  task.intervention.schedule.max_override = 400;
  SimConfig sim;
  NavEnv off(sim, task);
  task.intervention.planner = PlannerConfig{};
  NavEnv on(sim, task);
  const int maze_off = off.ScenarioIndex("maze_02"), maze_on = on.ScenarioIndex("maze_02");
  REQUIRE(off.sensed_map(0) == nullptr);
  GreedyPolicy greedy(on.model(maze_on).scenario().diagonal());
  Rng rng(3);
  int arrived_on = 0, arrived_off = 0, overridden = 0, steps_on = 0, steps_off = 0;
  const int variants = static_cast<int>(on.model(maze_on).variants().size());
  for (int v = 0; v < variants; ++v) {
    for (NavEnv* env : {&off, &on}) {
      const MultiAgentObs* obs = &env->Reset(7 + v, env == &on ? maze_on : maze_off, v);
      Eigen::MatrixX3d actions(env->num_agents(), 3);
      while (!env->done()) {
        greedy.Act(*obs, rng, &actions);
        obs = &env->Step(actions).obs;
        ++(env == &on ? steps_on : steps_off);
        if (env == &on) {
          for (int i = 0; i < env->num_agents(); ++i) {
            overridden += env->last_step().info.intervention_active[i];
            // Every return of the last scan is on the map (a cell holds it).
            if (env->state().arrived[i]) continue;
            const SensedMap* map = env->sensed_map(i);
            REQUIRE(map != nullptr);
            for (int r = 0; r < sim.lidar.num_rays; r += 25) {
              const double range = env->state().lidar_ranges(i, r);
              if (range >= sim.lidar.range) continue;
              const double a = 2 * kPi * r / sim.lidar.num_rays;
              const Scenario& sc = on.model(maze_on).scenario();
              const Eigen::Vector2d hit =
                  (env->state().position[i].head<2>() + range * Eigen::Vector2d(std::cos(a), std::sin(a)))
                      .cwiseMax(sc.bounds_min.head<2>() + Eigen::Vector2d::Constant(1e-6))
                      .cwiseMin(sc.bounds_max.head<2>() - Eigen::Vector2d::Constant(1e-6));  // a boundary return marks the edge cell
              INFO("agent " << i << " at " << env->state().position[i].transpose() << " ray " << r << " range " << range << " hit " << hit.transpose());
              CHECK(map->Occupied(hit));
            }
          }
        }
      }
      for (int i = 0; i < env->num_agents(); ++i) (env == &on ? arrived_on : arrived_off) += env->state().arrived[i];
    }
  }
  INFO("arrived without the map " << arrived_off << " in " << steps_off << " steps, with it " << arrived_on << " in " << steps_on);
  CHECK(overridden > 0);
  CHECK(arrived_on == 2 * variants);
  CHECK(arrived_on >= arrived_off);
  // Greedy flies straight at the goal between overrides; the escape that knows the way round
  // gets every UAV there in far fewer steps (2,744 -> 1,618 when written).
  CHECK(steps_on < 0.8 * steps_off);
}

TEST_CASE("SensedMap leaves out the returns on a skipped disc (a teammate) and joins no surface across it",
          "[intervention][sensed_map]") {
  // A wall 3 m east, a teammate (radius 0.3 m) 1.5 m east in front of it.
  const Eigen::Vector2d p(0.0, 0.0), mate(1.5, 0.0);
  std::vector<float> ranges = Scan(p, {{{3.0, -2.0}, {3.0, 2.0}}});
  int on_mate = 0;
  for (int i = 0; i < kRays; ++i) {
    const double angle = 2 * kPi * i / kRays;
    const Eigen::Vector2d d(std::cos(angle), std::sin(angle));
    // p + t d on the circle |x - mate| = 0.3: the nearer root.
    const double b = d.dot(p - mate), c = (p - mate).squaredNorm() - 0.09, disc = b * b - c;
    if (disc < 0) continue;
    const double t = -b - std::sqrt(disc);
    if (t > 0 && t < ranges[i]) {
      ranges[i] = static_cast<float>(t);
      ++on_mate;
    }
  }
  REQUIRE(on_mate > 10);
  PlannedMap with = MapOf(PlanConfig()), without = MapOf(PlanConfig());
  without.Integrate(p, ranges.data(), kRays, kRange);
  with.Integrate(p, ranges.data(), kRays, kRange, {mate}, 0.4);
  CHECK(without.Occupied({1.2, 0.0}));  // the teammate's near face, mapped as a wall
  for (double x = 1.0; x <= 2.0; x += 0.05)
    for (double y = -0.5; y <= 0.5; y += 0.05) CHECK_FALSE(with.Occupied({x, y}));
  // The wall outside the teammate's shadow is still mapped, the shadow itself is not joined over.
  for (double y : {-1.9, -1.0, 1.0, 1.9}) CHECK((with.Occupied({2.9, y}) || with.Occupied({3.1, y})));
  CHECK_FALSE((with.Occupied({2.9, 0.0}) || with.Occupied({3.1, 0.0})));
  CHECK(with.num_occupied() < without.num_occupied());
}

TEST_CASE("NavEnv: planner.skip_teammates ends the symmetric livelock of two UAVs that map each other as walls",
          "[intervention][sensed_map]") {
  // Scripted greedy + the shipped team's override and filter options on maze_03 without noise:
  // pair p2 is mirror-symmetric and its two UAVs meet head-on; with each mapped as a wall on the
  // other's map they plan back, then forward, for the rest of the episode (docs/task.md).
  TaskConfig task = LoadTaskConfig(std::string(COOPNAV_SOURCE_DIR) + "/data/configs/eval/scripted_shipped.json");
  REQUIRE(task.intervention.planner.has_value());
  REQUIRE(task.safety.enabled);
  const SimConfig sim;  // no start jitter or noise: every variant is one deterministic flight
  // At the SPEC's override speed. At full speed (the shipped 1.0) two of pair p2's four variants
  // still time out with the teammates left out: the two UAVs then plan straight at each other and
  // the safety filter's agent constraint stops both, mirror-symmetrically (docs/task.md).
  task.intervention.action.speed = 0.8;
  task.intervention.planner->skip_teammates = false;
  NavEnv mapped(sim, task);
  task.intervention.planner->skip_teammates = true;
  NavEnv skipped(sim, task);
  const int maze = skipped.ScenarioIndex("maze_03");
  REQUIRE(mapped.ScenarioIndex("maze_03") == maze);
  GreedyPolicy greedy(skipped.model(maze).scenario().diagonal());
  Rng rng(1);
  const int variants = static_cast<int>(skipped.model(maze).variants().size());
  int arrived_mapped = 0, arrived_skipped = 0;
  for (int v = 0; v < variants; ++v) {
    for (NavEnv* env : {&mapped, &skipped}) {
      const MultiAgentObs* obs = &env->Reset(5, maze, v);
      Eigen::MatrixX3d actions(env->num_agents(), 3);
      while (!env->done()) {
        greedy.Act(*obs, rng, &actions);
        obs = &env->Step(actions).obs;
        for (int i = 0; i < env->num_agents(); ++i)
          for (const char c : env->last_step().info.collisions[i]) CHECK(c == 0);
      }
      for (int i = 0; i < env->num_agents(); ++i) (env == &skipped ? arrived_skipped : arrived_mapped) += env->state().arrived[i];
    }
  }
  INFO("arrived with teammates mapped " << arrived_mapped << ", left out " << arrived_skipped << " of " << 2 * variants);
  CHECK(arrived_skipped == 2 * variants);
  CHECK(arrived_mapped < arrived_skipped);  // the livelock this option is for (pair p2: 0 of 8 when written)
}
