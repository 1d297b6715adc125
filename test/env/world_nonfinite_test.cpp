// The simulator never steps from a non-finite state and refuses configs that would produce one.
#include <catch2/catch.hpp>

#include <cmath>

#include "coopnav/core/error.hpp"
#include "coopnav/env/world.hpp"
#include "test_scenes.hpp"

using namespace coopnav;
using coopnav::test::Arena;
using coopnav::test::kOneAgentPair;

TEST_CASE("WorldModel::Step rejects a non-finite state naming the agent and field", "[env][world][nonfinite]") {
  const char* two_agents = R"({"starts":[[2,8],[2,12]],"goals":[[18,8],[18,12]]})";
  const WorldModel model(Arena("", two_agents), SimConfig{});
  WorldState s = model.MakeState();
  model.Reset(1, 0, &s);
  model.Step(Eigen::MatrixX3d::Zero(2, 3), &s);  // one good step: the next one is step 2
  SECTION("position") {
    s.position[1].y() = NAN;
    REQUIRE_THROWS_WITH(model.Step(Eigen::MatrixX3d::Zero(2, 3), &s),
                        Catch::Contains("state position of agent 1 is not finite before step 2"));
  }
  SECTION("velocity") {
    s.velocity[0].z() = -INFINITY;
    REQUIRE_THROWS_WITH(model.Step(Eigen::MatrixX3d::Zero(2, 3), &s),
                        Catch::Contains("state velocity of agent 0 is not finite before step 2"));
  }
  CHECK(s.step == 1);  // the refused step did not advance the episode
}

TEST_CASE("A simulator config that would make NaN velocities is refused", "[env][world][nonfinite]") {
  // v_max = inf turns a zero command into 0 * inf = NaN.
  SimConfig c;
  c.uav.v_max_xy = INFINITY;
  REQUIRE_THROWS_WITH(WorldModel(Arena("", kOneAgentPair), c), Catch::Contains("sim.uav.v_max_xy: expected a finite number, got inf"));
  SimConfig d;
  d.lidar.range = NAN;
  REQUIRE_THROWS_WITH(WorldModel(Arena("", kOneAgentPair), d), Catch::Contains("sim.lidar.range: expected a finite number"));
}
