// The path guide: the follower's map and plan, read instead of flown.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/env/world.hpp"
#include "coopnav/task/path_guide.hpp"
#include "coopnav/task/policy.hpp"
#include "env/test_scenes.hpp"

using namespace coopnav;

namespace {

PathGuide GuideFor(const WorldModel& model, const GuideConfig& config = {}) {
  PathGuide guide(config, model.config());
  const Scenario& sc = model.scenario();
  guide.Resize(model.num_agents(), sc.bounds_min.head<2>(), sc.bounds_max.head<2>());
  return guide;
}

// One episode flown by the follower, the guide updated beside it; `check` sees both after the
// reset and after every step.
template <typename Check>
void FlyFollower(const WorldModel& model, std::uint64_t seed, int variant, int max_steps, Check check) {
  WorldState s = model.MakeState();
  model.Reset(seed, variant, &s);
  PathGuide guide = GuideFor(model);
  guide.Reset(s);
  PlannerFollowerPolicy follower;
  follower.Reset(model.num_agents());
  const MultiAgentObs obs;  // the follower reads the world, not the observation
  Rng rng(1);
  Eigen::MatrixX3d actions;
  for (int t = 0; t < max_steps && !s.done; ++t) {
    follower.ActInWorld(model, s, obs, rng, &actions);
    check(s, guide, follower, actions);
    model.Step(actions, &s);
    guide.Update(s);
  }
}

}  // namespace

TEST_CASE("PathGuide reads the follower's plan: its look-ahead point is the one the follower flies at", "[task][path_guide]") {
  // maze_05, both UAVs, the follower flying (variant 4: without the filter they arrive at steps
  // 75 and 78): at every step the guide's maps and paths are the follower's (the same scans,
  // integrated and replanned in the same order), and the look-ahead offset points where the
  // follower's command points (its bearing, at full speed).
  const WorldModel model(LoadScenario("maze_05"), SimConfig{});
  const double d_max = model.scenario().diagonal();
  int steps = 0, arrivals = 0;
  std::vector<GuideReading> before_arrival(model.num_agents());
  std::vector<char> was_arrived(model.num_agents(), 0);
  FlyFollower(model, 2, 4, 400, [&](const WorldState& s, const PathGuide& guide, const PlannerFollowerPolicy& follower,
                                    const Eigen::MatrixX3d& actions) {
    ++steps;
    for (int i = 0; i < model.num_agents(); ++i) {
      const GuideReading& r = guide.reading(i);
      INFO("step " << s.step << " agent " << i);
      if (s.arrived[i]) {
        // Arrived: the reading keeps its value from the last step flown.
        if (!was_arrived[i]) ++arrivals, was_arrived[i] = 1;
        CHECK(r.lookahead_offset == before_arrival[i].lookahead_offset);
        CHECK(r.remaining_length == before_arrival[i].remaining_length);
        continue;
      }
      before_arrival[i] = r;
      const MapPlanner& mine = guide.plans().planner(i);
      const MapPlanner& flown = follower.plans()->planner(i);
      CHECK(mine.path() == flown.path());
      CHECK(guide.plans().map(i).occupied() == follower.plans()->map(i).occupied());
      REQUIRE(r.has_path);  // maze_05's goals are reachable on the maps
      const Eigen::Vector2d p = s.position[i].head<2>(), goal = s.goal[i].head<2>();
      // The look-ahead point is a path point (or the goal), at most a cell past the look-ahead.
      const Eigen::Vector2d aim = p + r.lookahead_offset;
      CHECK((aim - mine.aim_point()).norm() < 1e-9);
      CHECK(r.lookahead_offset.norm() <= guide.lookahead() + 0.5);
      if (r.lookahead_offset.norm() > 1e-6) {
        const Eigen::Vector2d command = actions.row(i).head<2>().transpose();
        CHECK(std::remainder(std::atan2(command.y(), command.x()) -
                                 std::atan2(r.lookahead_offset.y(), r.lookahead_offset.x()),
                             2 * M_PI) == Approx(0.0).margin(1e-9));
      }
      // Along the path: never shorter than the straight line, and within the block's scale.
      CHECK(r.remaining_length >= (goal - p).norm() - 1e-9);
      CHECK(r.remaining_length < 2 * d_max);
      float block[kPathGuideWidth];
      EncodePathGuide(r, guide.lookahead(), d_max, block);
      CHECK(block[3] == 1.0f);
      for (const float x : block) {
        CHECK(x >= kPathGuideRange.low);
        CHECK(x <= kPathGuideRange.high);
      }
    }
  });
  CHECK(steps > 20);
  CHECK(arrivals >= 1);  // the arrival rule was exercised
}

TEST_CASE("PathGuide round a wall: the look-ahead leads to its end, the remaining length is the detour", "[task][path_guide]") {
  // A wall x = 10 from y = 0 to y = 16 (0.2 m thick), open above; a UAV from (5, 10) to (15, 10).
  // From (5, 10) the LiDAR sees the wall's upper end ((10, 16) is 7.8 m away), and the unknown
  // cells count free: the plan goes over its end. The detour through (10, 16.5) (the end plus
  // the 0.35 m clearance and half the thickness) is 2 * hypot(5, 6.5) = 16.40 m; the straight
  // line 10 m. The planner keeps up to its 1 m margin off the returns where it can (through
  // y = 16.1 + 1, the capped end plus the margin: 2 hypot(5, 7.1) = 17.37 m), and a path of
  // 8-neighbour cells runs up to 8 % longer than the straight legs it follows.
  const WorldModel model(test::Arena(R"({"wall":{"from":[10,0],"to":[10,16],"thickness":0.2}})",
                                     R"({"starts":[[5,10]],"goals":[[15,10]]})"),
                         SimConfig{});
  WorldState s = model.MakeState();
  model.Reset(1, 0, &s);
  PathGuide guide = GuideFor(model);
  guide.Reset(s);
  const GuideReading& r = guide.reading(0);
  REQUIRE(r.has_path);
  // Up and to the right, towards the wall's end (bearing of (10, 16.5) from (5, 10): 52 degrees).
  const double bearing = std::atan2(r.lookahead_offset.y(), r.lookahead_offset.x()) * 180.0 / M_PI;
  CHECK(bearing > 30.0);
  CHECK(bearing < 75.0);
  CHECK(r.lookahead_offset.norm() == Approx(guide.lookahead()).margin(0.4));
  CHECK(r.remaining_length > 16.40);
  CHECK(r.remaining_length < 17.37 * 1.082);
  // Every path point keeps to the open side: none crosses the wall below its end.
  for (const Eigen::Vector2d& q : guide.plans().planner(0).path())
    if (std::abs(q.x() - 10.0) < 0.5) CHECK(q.y() > 16.1 + 0.35);
}

TEST_CASE("PathGuide has no path when the scans wall the UAV in, and finds it again when they see through", "[task][path_guide]") {
  const WorldModel model(test::Arena("", test::kOneAgentPair), SimConfig{});
  WorldState s = model.MakeState();
  model.Reset(1, 0, &s);
  // A ring of returns 1.5 m all round (every ray): the map shows the UAV enclosed.
  s.lidar_ranges.setConstant(1.5f);
  PathGuide guide = GuideFor(model);
  guide.Reset(s);
  const GuideReading& r = guide.reading(0);
  CHECK_FALSE(r.has_path);
  // Without a path the straight line: goal (18, 10) from (2, 10), 16 m east; the offset is the
  // 2 m look-ahead along it, the remaining length the 16 m.
  CHECK(r.lookahead_offset.x() == Approx(2.0));
  CHECK(r.lookahead_offset.y() == Approx(0.0).margin(1e-12));
  CHECK(r.remaining_length == Approx(16.0));
  float block[kPathGuideWidth];
  EncodePathGuide(r, guide.lookahead(), model.scenario().diagonal(), block);
  CHECK(block[0] == Approx(1.0));
  CHECK(block[3] == 0.0f);
  // The next scan is the real one (nothing within 12 m east): replanning clears the cells it
  // sees through, and the straight path east appears.
  model.UpdateLidar(&s);
  guide.Update(s);
  CHECK(guide.reading(0).has_path);
  CHECK(guide.reading(0).lookahead_offset.x() > 1.5);
  CHECK(guide.reading(0).remaining_length == Approx(16.0).margin(0.3));
}

TEST_CASE("PathGuide is deterministic: two runs of an episode read the same, bit for bit", "[task][path_guide]") {
  const WorldModel model(LoadScenario("maze_04"), SimConfig{});
  std::vector<std::vector<GuideReading>> runs[2];
  for (auto& run : runs) {
    FlyFollower(model, 7, 1, 60, [&](const WorldState&, const PathGuide& guide, const PlannerFollowerPolicy&,
                                     const Eigen::MatrixX3d&) {
      std::vector<GuideReading> step;
      for (int i = 0; i < guide.num_agents(); ++i) step.push_back(guide.reading(i));
      run.push_back(step);
    });
  }
  REQUIRE(runs[0].size() == runs[1].size());
  REQUIRE(runs[0].size() > 10);
  for (std::size_t t = 0; t < runs[0].size(); ++t)
    for (std::size_t i = 0; i < runs[0][t].size(); ++i) {
      INFO("step " << t << " agent " << i);
      CHECK(runs[0][t][i].lookahead_offset == runs[1][t][i].lookahead_offset);
      CHECK(runs[0][t][i].remaining_length == runs[1][t][i].remaining_length);
      CHECK(runs[0][t][i].has_path == runs[1][t][i].has_path);
    }
}

TEST_CASE("PathGuide refuses bad input with a message: sizes, order of calls, agent index, config", "[task][path_guide]") {
  const WorldModel model(LoadScenario("maze_05"), SimConfig{});
  WorldState s = model.MakeState();
  model.Reset(1, 0, &s);
  PathGuide guide = GuideFor(model);
  CHECK_THROWS_WITH(guide.Update(s), Catch::Contains("Update before Reset"));
  guide.Reset(s);
  CHECK_THROWS_WITH(guide.reading(2), Catch::Contains("agent 2 outside [0, 2)"));
  CHECK_THROWS_WITH(guide.reading(-1), Catch::Contains("agent -1"));
  WorldState wrong = s;
  wrong.lidar_ranges.resize(2, 100);
  CHECK_THROWS_WITH(guide.Update(wrong), Catch::Contains("(2, 100), expected (2, 500)"));
  PathGuide one(GuideConfig{}, model.config());
  one.Resize(1, {0.0, 0.0}, {20.0, 20.0});
  CHECK_THROWS_WITH(one.Reset(s), Catch::Contains("Reset with 2 agents, resized for 1"));
  GuideConfig bad;
  bad.planner.lookahead = 0.0;
  CHECK_THROWS_AS(PathGuide(bad, model.config()), Error);
  bad = GuideConfig{};
  bad.planner.cell = -0.25;
  CHECK_THROWS_WITH(PathGuide(bad, model.config()), Catch::Contains("planner.cell must be > 0 m, got -0.25"));
  CHECK_THROWS_WITH(guide.Resize(64, {0.0, 0.0}, {1000.0, 1000.0}), Catch::Contains("kMaxFollowerCells"));
  CHECK_THROWS_WITH(guide.Resize(2, {0.0, 0.0}, {0.0, 20.0}), Catch::Contains("empty bounds"));
  CHECK_THROWS_WITH(guide.Resize(-1, {0.0, 0.0}, {20.0, 20.0}), Catch::Contains("num_agents must be >= 0, got -1"));
}
