#include <catch2/catch.hpp>

#include <cmath>

#include "coopnav/core/error.hpp"
#include "coopnav/env/world.hpp"
#include "test_scenes.hpp"

using namespace coopnav;
using coopnav::test::Arena;
using coopnav::test::kOneAgentPair;

namespace {
Eigen::MatrixX3d Act(double x, double y = 0, double z = 0, int n = 1) {
  Eigen::MatrixX3d a(n, 3);
  for (int i = 0; i < n; ++i) a.row(i) << x, y, z;
  return a;
}
}  // namespace

TEST_CASE("Reset puts UAVs at their starts at take-off altitude with zero velocity", "[env][world]") {
  const WorldModel model(Arena("", kOneAgentPair), SimConfig{});
  WorldState s = model.MakeState();
  model.Reset(1, 0, &s);
  CHECK(s.position[0].isApprox(Eigen::Vector3d(2, 10, 1.8)));
  CHECK(s.velocity[0].isZero());
  CHECK(s.goal[0].isApprox(Eigen::Vector3d(18, 10, 1.8)));
  CHECK(s.step == 0);
  CHECK_FALSE(s.done);
}

TEST_CASE("Velocity follows the command with a first-order lag", "[env][world]") {
  const WorldModel model(Arena("", kOneAgentPair), SimConfig{});
  WorldState s = model.MakeState();
  model.Reset(1, 0, &s);
  // tau = 0.3 s, dt = 0.1 s: v_k = v_max (1 - exp(-k dt / tau)); hand values for k = 1, 3.
  model.Step(Act(1.0), &s);
  CHECK(s.velocity[0].x() == Approx(2.0 * (1 - std::exp(-1.0 / 3.0))));  // 0.5669
  CHECK(s.position[0].x() == Approx(2.0 + 0.1 * 0.566937));
  model.Step(Act(1.0), &s);
  model.Step(Act(1.0), &s);
  CHECK(s.velocity[0].x() == Approx(2.0 * (1 - std::exp(-1.0))));  // 1.2642
  // Vertical and lateral scale: v_max_z = 1, v_max_xy = 2.
  model.Reset(1, 0, &s);
  for (int k = 0; k < 40; ++k) model.Step(Act(0, 0.5, 0), &s);
  CHECK(s.velocity[0].y() == Approx(1.0).margin(1e-5));
  model.Reset(1, 0, &s);
  for (int k = 0; k < 5; ++k) model.Step(Act(0, 0, 0.5), &s);
  CHECK(s.velocity[0].z() == Approx(0.5 * (1 - std::exp(-5.0 / 3.0))));
}

TEST_CASE("Out-of-range actions are clipped and non-finite actions throw", "[env][world]") {
  const WorldModel model(Arena("", kOneAgentPair), SimConfig{});
  WorldState s = model.MakeState();
  model.Reset(1, 0, &s);
  model.Step(Act(5.0, -3.0), &s);
  CHECK(s.action[0].isApprox(Eigen::Vector3d(1, -1, 0)));
  REQUIRE_THROWS_WITH(model.Step(Act(NAN), &s), Catch::Contains("agent 0 component 0 is not finite"));
  REQUIRE_THROWS_WITH(model.Step(Act(0, 0, INFINITY), &s), Catch::Contains("agent 0 component 2"));
  REQUIRE_THROWS_WITH(model.Step(Act(0, 0, 0, 2), &s), Catch::Contains("expected 1 rows"));
}

TEST_CASE("Step before Reset and after the end throws", "[env][world]") {
  const WorldModel model(Arena("", kOneAgentPair, "", 3), SimConfig{});
  WorldState s = model.MakeState();
  REQUIRE_THROWS_WITH(model.Step(Act(0), &s), Catch::Contains("before Reset"));
  model.Reset(1, 0, &s);
  for (int k = 0; k < 3; ++k) model.Step(Act(0), &s);
  CHECK(s.done);
  CHECK(s.truncated);
  REQUIRE_THROWS_WITH(model.Step(Act(0), &s), Catch::Contains("finished episode"));
}

TEST_CASE("sim.max_steps caps the scenario's horizon and never extends it", "[env][world]") {
  CHECK(CappedSteps(500, 0) == 500);
  CHECK(CappedSteps(500, 200) == 200);
  CHECK(CappedSteps(500, 800) == 500);
  CHECK(CappedSteps(0, 200) == 200);
  for (const auto& [cap, expected] : {std::pair{2, 2}, std::pair{0, 5}, std::pair{9, 5}}) {
    SimConfig config;
    config.max_steps = cap;
    const WorldModel model(Arena("", kOneAgentPair, "", 5), config);
    WorldState s = model.MakeState();
    model.Reset(1, 0, &s);
    int steps = 0;
    while (!s.done) {
      model.Step(Act(0), &s);
      ++steps;
    }
    CHECK(steps == expected);
    CHECK(s.truncated);
  }
  CHECK(ParseSimConfig(R"({"max_steps": 7})", "t").max_steps == 7);
  CHECK(ParseSimConfig(SimConfigToJson(ParseSimConfig(R"({"max_steps": 7})", "t")), "t").max_steps == 7);
  REQUIRE_THROWS_WITH(ParseSimConfig(R"({"max_steps": -1})", "sim.json"),
                      Catch::Contains("sim.json") && Catch::Contains("/max_steps"));
}

TEST_CASE("No tunnelling through a 0.1 m wall at full speed", "[env][world][collision]") {
  const WorldModel model(Arena(R"({"wall":{"from":[6,5],"to":[6,15],"thickness":0.1}})", kOneAgentPair), SimConfig{});
  WorldState s = model.MakeState();
  model.Reset(1, 0, &s);
  int static_hits = 0;
  for (int k = 0; k < 100; ++k) {
    model.Step(Act(1.0), &s);
    static_hits += s.collided[0][static_cast<int>(CollisionType::kStatic)];
    REQUIRE(s.position[0].x() < 6.0 - 0.05 - 0.3 + 1e-9);  // never inside or past the wall
  }
  CHECK(static_hits > 0);
  // It stopped within one substep (<= radius / 2) of the wall, with zero velocity.
  CHECK(s.position[0].x() > 6.0 - 0.05 - 0.3 - 0.15 - 1e-9);
  CHECK(s.velocity[0].isZero());
}

TEST_CASE("Floor, ceiling and boundary are static collisions", "[env][world][collision]") {
  const WorldModel model(Arena("", kOneAgentPair), SimConfig{});
  WorldState s = model.MakeState();
  for (const Eigen::Vector3d& dir : {Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(-1, 0, 0)}) {
    model.Reset(1, 0, &s);
    bool hit = false;
    for (int k = 0; k < 60 && !hit; ++k) {
      model.Step(Act(dir.x(), dir.y(), dir.z()), &s);
      hit = s.collided[0][static_cast<int>(CollisionType::kStatic)];
    }
    CHECK(hit);
    CHECK(s.position[0].z() >= 0.3 - 1e-9);
    CHECK(s.position[0].z() <= 3.0 - 0.3 + 1e-9);
    CHECK(s.position[0].x() >= 0.3 - 1e-9);
  }
}

TEST_CASE("Two UAVs flying at each other record an agent collision", "[env][world][collision]") {
  const WorldModel model(Arena("", R"({"starts":[[5,10],[9,10]],"goals":[[18,2],[2,18]]})"), SimConfig{});
  WorldState s = model.MakeState();
  model.Reset(1, 0, &s);
  Eigen::MatrixX3d a(2, 3);
  a << 1, 0, 0, -1, 0, 0;
  bool hit = false;
  for (int k = 0; k < 30 && !hit; ++k) {
    model.Step(a, &s);
    hit = s.collided[0][1] || s.collided[1][1];
  }
  CHECK(hit);
  CHECK((s.position[0] - s.position[1]).norm() >= 0.6 - 1e-9);
}

TEST_CASE("Arrival, hover, and the end of the episode", "[env][world]") {
  const WorldModel model(Arena("", R"({"starts":[[2,10],[2,4]],"goals":[[6,10],[18,4]]})"), SimConfig{});
  WorldState s = model.MakeState();
  model.Reset(1, 0, &s);
  Eigen::MatrixX3d a(2, 3);
  a << 1, 0, 0, 1, 0, 0;
  while (!s.arrived[0]) model.Step(a, &s);
  const int t0 = s.arrival_step[0];
  CHECK((s.position[0] - s.goal[0]).norm() < 2.0);
  const Eigen::Vector3d hover = s.position[0];
  model.Step(a, &s);
  CHECK(s.position[0] == hover);  // ignores its action
  CHECK(s.action[0].isZero());
  CHECK(s.arrival_step[0] == t0);
  CHECK_FALSE(s.done);
  while (!s.done) model.Step(a, &s);
  CHECK(s.AllArrived());
  CHECK_FALSE(s.truncated);
  CHECK(s.arrived[0]);
}

TEST_CASE("Moving obstacles reverse at the ends of their segment", "[env][world][moving]") {
  const WorldModel model(
      Arena("", kOneAgentPair, R"({"size":[1,1,3],"from":[10,3,1.5],"to":[10,6,1.5],"speed":1.5})"), SimConfig{});
  WorldState s = model.MakeState();
  model.Reset(3, 0, &s);
  double lo = 1e9, hi = -1e9;
  int reversals = 0;
  double last_dir = s.moving_direction[0];
  for (int k = 0; k < 100; ++k) {
    const double y0 = s.moving_center[0].y();
    model.Step(Act(0), &s);
    const double dy = s.moving_center[0].y() - y0;
    CHECK(std::abs(dy) <= 0.15 + 1e-9);  // 1.5 m/s * 0.1 s
    lo = std::min(lo, s.moving_center[0].y());
    hi = std::max(hi, s.moving_center[0].y());
    if (s.moving_direction[0] != last_dir) ++reversals;
    last_dir = s.moving_direction[0];
  }
  CHECK(lo >= 3.0 - 1e-9);
  CHECK(hi <= 6.0 + 1e-9);
  CHECK(lo < 3.2);
  CHECK(hi > 5.8);
  CHECK(reversals >= 4);  // 10 s at 1.5 m/s over a 3 m segment: 5 ends
}

TEST_CASE("A moving obstacle that sweeps into a hovering UAV pushes it out", "[env][world][moving]") {
  // The box sweeps along x through the UAV's position. The loader refuses a start inside a sweep
  // (issue 21), so the start is moved there after loading from one beside it.
  Scenario arena =
      Arena("", R"({"starts":[[10,12]],"goals":[[18,18]]})", R"({"size":[1,1,3],"from":[6,10,1.5],"to":[14,10,1.5],"speed":1.5})");
  arena.pairs[0].starts[0] = Eigen::Vector2d(10, 10);
  const WorldModel model(std::move(arena), SimConfig{});
  WorldState s = model.MakeState();
  bool hit = false;
  for (std::uint64_t seed = 0; seed < 4 && !hit; ++seed) {
    model.Reset(seed, 0, &s);
    for (int k = 0; k < 80; ++k) {
      model.Step(Act(0), &s);
      hit = hit || s.collided[0][static_cast<int>(CollisionType::kDynamic)];
      // Never left inside the box.
      const Eigen::Vector3d local = s.position[0] - s.moving_center[0];
      const Eigen::Vector3d closest = local.cwiseMax(-Eigen::Vector3d(0.5, 0.5, 1.5)).cwiseMin(Eigen::Vector3d(0.5, 0.5, 1.5));
      REQUIRE((local - closest).norm() >= 0.3 - 1e-3);
    }
  }
  CHECK(hit);
}

TEST_CASE("The same seed gives bit-identical trajectories and different seeds differ", "[env][world][determinism]") {
  const WorldModel model(LoadScenario("maze_07"), SimConfig{});
  auto run = [&](std::uint64_t seed) {
    WorldState s = model.MakeState();
    model.Reset(seed, 1, &s);
    Rng policy(seed + 100);
    std::vector<double> trace;
    Eigen::MatrixX3d a(model.num_agents(), 3);
    for (int k = 0; k < 200 && !s.done; ++k) {
      for (int i = 0; i < a.rows(); ++i)
        for (int c = 0; c < 3; ++c) a(i, c) = policy.Uniform(-1, 1);
      model.Step(a, &s);
      for (int i = 0; i < a.rows(); ++i) trace.insert(trace.end(), s.position[i].data(), s.position[i].data() + 3);
      trace.push_back(s.moving_center[0].y());
      trace.push_back(s.lidar_ranges(0, 17));
    }
    return trace;
  };
  const auto a = run(5), b = run(5), c = run(6);
  REQUIRE(a == b);
  REQUIRE(a != c);
}

TEST_CASE("Extra agents can be added for scaling", "[env][world]") {
  const WorldModel model(LoadScenario("maze_05"), SimConfig{}, 16);
  WorldState s = model.MakeState();
  model.Reset(1, 0, &s);
  REQUIRE(s.num_agents() == 16);
  for (int i = 0; i < 16; ++i) CHECK_FALSE(model.CollidesStatic(s.position[i]));
  model.Step(Eigen::MatrixX3d::Zero(16, 3), &s);
}

TEST_CASE("SimConfig parses from JSON and rejects bad fields", "[env][config]") {
  const SimConfig c = ParseSimConfig(R"({"dt":0.05,"uav":{"radius":0.25},"lidar":{"num_rays":360}})", "sim.json");
  CHECK(c.dt == 0.05);
  CHECK(c.uav.radius == 0.25);
  CHECK(c.uav.v_max_xy == 2.0);
  CHECK(c.lidar.num_rays == 360);
  REQUIRE_THROWS_WITH(ParseSimConfig(R"({"uav":{"radius":-1}})", "sim.json"), Catch::Contains("sim.json: /uav/radius"));
  REQUIRE_THROWS_WITH(ParseSimConfig(R"({"lidar":{"rays":3}})", "sim.json"), Catch::Contains("/lidar/rays: unknown key"));
  const SimConfig back = ParseSimConfig(SimConfigToJson(c), "round.json");
  CHECK(back.lidar.num_rays == 360);
  CHECK(back.dt == 0.05);
}
