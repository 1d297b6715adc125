// Evaluation noise (domain randomisation): sim.start_jitter and sim.uav.command_sigma, next to
// the existing LiDAR range noise. Off by default, and off means bit-identical to no option at all.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/env/world.hpp"
#include "test_scenes.hpp"

using namespace coopnav;

namespace {

SimConfig Noisy(double start_jitter, double command_sigma, double lidar_sigma) {
  SimConfig c;
  c.start_jitter = start_jitter;
  c.uav.command_sigma = command_sigma;
  c.lidar.noise_sigma = lidar_sigma;
  return c;
}

// Positions of every agent after each step of a rollout whose actions come from Rng(policy_seed).
std::vector<double> Rollout(const WorldModel& model, std::uint64_t seed, int variant, int steps,
                            std::uint64_t policy_seed = 100) {
  WorldState s = model.MakeState();
  model.Reset(seed, variant, &s);
  Rng policy(policy_seed);
  Eigen::MatrixX3d a(model.num_agents(), 3);
  std::vector<double> trace;
  for (int k = 0; k < steps && !s.done; ++k) {
    for (int i = 0; i < a.rows(); ++i)
      for (int c = 0; c < 3; ++c) a(i, c) = policy.Uniform(-1, 1);
    model.Step(a, &s);
    for (int i = 0; i < a.rows(); ++i) trace.insert(trace.end(), s.position[i].data(), s.position[i].data() + 3);
  }
  return trace;
}

std::vector<Eigen::Vector3d> StartsAfterReset(const WorldModel& model, std::uint64_t seed, int variant) {
  WorldState s = model.MakeState();
  model.Reset(seed, variant, &s);
  return s.start;
}

}  // namespace

TEST_CASE("Noise options at 0 leave the simulation bit-identical", "[env][world][noise]") {
  const SimConfig explicit_zero =
      ParseSimConfig(R"({"start_jitter": 0, "uav": {"command_sigma": 0}})", "zero.json");
  for (const char* name : {"maze_01", "maze_07"}) {
    INFO(name);
    const WorldModel plain(LoadScenario(name), SimConfig{});
    const WorldModel zero(LoadScenario(name), explicit_zero);
    // Fixed actions, 100 steps: forward-left for agent 0, others backwards-right and climbing.
    auto fixed = [](const WorldModel& model) {
      WorldState s = model.MakeState();
      model.Reset(7, 1, &s);
      Eigen::MatrixX3d a(model.num_agents(), 3);
      for (int i = 0; i < a.rows(); ++i) a.row(i) << (i == 0 ? 0.8 : -0.6), (i == 0 ? 0.3 : -0.5), 0.1 * i;
      std::vector<double> trace;
      for (int k = 0; k < 100 && !s.done; ++k) {
        model.Step(a, &s);
        for (int i = 0; i < a.rows(); ++i) trace.insert(trace.end(), s.position[i].data(), s.position[i].data() + 3);
      }
      return trace;
    };
    REQUIRE(fixed(plain) == fixed(zero));
    REQUIRE(Rollout(plain, 3, 0, 100) == Rollout(zero, 3, 0, 100));
  }
}

TEST_CASE("The same seed gives the same noisy episode", "[env][world][noise][determinism]") {
  for (const char* name : {"maze_01", "maze_07"}) {
    INFO(name);
    const WorldModel model(LoadScenario(name), Noisy(0.3, 0.1, 0.02));
    const auto a = Rollout(model, 11, 2, 50), b = Rollout(model, 11, 2, 50);
    REQUIRE(a.size() == 50u * model.num_agents() * 3);
    REQUIRE(a == b);
    // And the noise is really there.
    const WorldModel clean(LoadScenario(name), SimConfig{});
    CHECK(a != Rollout(clean, 11, 2, 50));
  }
}

TEST_CASE("Different seeds give different jittered starts and different noisy trajectories", "[env][world][noise]") {
  // maze_01 is static: without noise the seed changes nothing (same variant, same actions).
  const WorldModel clean(LoadScenario("maze_01"), SimConfig{});
  REQUIRE(Rollout(clean, 1, 0, 60) == Rollout(clean, 2, 0, 60));

  const WorldModel jittered(LoadScenario("maze_01"), Noisy(0.5, 0.0, 0.0));
  const auto s1 = StartsAfterReset(jittered, 1, 0), s2 = StartsAfterReset(jittered, 2, 0);
  const auto nominal = StartsAfterReset(clean, 1, 0);
  for (int i = 0; i < jittered.num_agents(); ++i) {
    CHECK(s1[i] != s2[i]);
    CHECK(s1[i] != nominal[i]);
    CHECK(s1[i].z() == nominal[i].z());  // take-off altitude
  }

  const WorldModel noisy(LoadScenario("maze_01"), Noisy(0.0, 0.1, 0.0));
  CHECK(StartsAfterReset(noisy, 1, 0) == nominal);  // command noise does not move the starts
  const auto t1 = Rollout(noisy, 1, 0, 60), t2 = Rollout(noisy, 2, 0, 60);
  CHECK(t1 != t2);
  CHECK(t1 != Rollout(clean, 1, 0, 60));
}

TEST_CASE("Jittered starts are collision-free, apart and within the jitter radius on every built-in scenario",
          "[env][world][noise]") {
  for (const char* name : {"maze_01", "maze_02", "maze_03", "maze_04", "maze_05", "maze_06", "maze_07", "maze_mix"}) {
    INFO(name);
    for (double jitter : {1.0, 5.0}) {
      INFO("start_jitter " << jitter);
      const WorldModel model(LoadScenario(name), Noisy(jitter, 0.0, 0.0));
      const Scenario& sc = model.scenario();
      const double r = model.config().uav.radius, z = model.config().uav.takeoff_z;
      const int n = model.num_agents();
      const int num_variants = static_cast<int>(model.variants().size());
      WorldState s = model.MakeState();
      int moved = 0;
      double max_offset = 0;
      for (int k = 0; k < 500; ++k) {
        const int variant = k % num_variants;
        model.Reset(1000 + k, variant, &s);
        const PairVariant& pv = model.variants()[variant];
        for (int i = 0; i < n; ++i) {
          const Eigen::Vector3d nominal(pv.starts[i].x(), pv.starts[i].y(), z);
          const double offset = (s.start[i] - nominal).norm();
          REQUIRE(offset <= jitter + 1e-12);
          REQUIRE(s.start[i].z() == z);
          REQUIRE(s.position[i] == s.start[i]);
          REQUIRE(s.goal[i] == Eigen::Vector3d(pv.goals[i].x(), pv.goals[i].y(), z));  // goals stay put
          REQUIRE_FALSE(model.CollidesStatic(s.start[i]));
          REQUIRE(s.start[i].x() - r >= sc.bounds_min.x());
          REQUIRE(s.start[i].x() + r <= sc.bounds_max.x());
          REQUIRE(s.start[i].y() - r >= sc.bounds_min.y());
          REQUIRE(s.start[i].y() + r <= sc.bounds_max.y());
          for (int j = 0; j < i; ++j) REQUIRE((s.start[i] - s.start[j]).norm() >= 2 * r + 0.1);
          moved += offset > 0;
          max_offset = std::max(max_offset, offset);
        }
      }
      // Most draws succeed (the nominal fallback is rare), and they fill the disk.
      CHECK(moved > 500 * n / 2);
      CHECK(max_offset > 0.8 * jitter);
    }
  }
}

TEST_CASE("Command noise perturbs the flown command, not the recorded action", "[env][world][noise]") {
  const WorldModel model(coopnav::test::Arena("", coopnav::test::kOneAgentPair), Noisy(0.0, 0.2, 0.0));
  WorldState s = model.MakeState();
  model.Reset(5, 0, &s);
  Eigen::MatrixX3d a(1, 3);
  a << 3.0, 0.0, 0.0;  // clipped to 1: the noise is added after the clip
  model.Step(a, &s);
  CHECK(s.action[0] == Eigen::Vector3d(1, 0, 0));
  CHECK(s.velocity[0].y() != 0.0);  // lateral noise reached the dynamics
  CHECK(s.velocity[0].z() != 0.0);
  // The flown command is clipped to [-1, 1] again: speed never exceeds the limits.
  for (int k = 0; k < 200 && !s.done; ++k) {
    model.Step(a, &s);
    REQUIRE(std::abs(s.velocity[0].x()) <= 2.0 + 1e-12);
    REQUIRE(std::abs(s.velocity[0].y()) <= 2.0 + 1e-12);
  }
}

TEST_CASE("Command noise and start jitter do not shift the other random streams", "[env][world][noise]") {
  // Moving-obstacle phases and motion do not depend on the UAVs; the LiDAR noise at reset sees the
  // same positions and the same episode RNG.
  const WorldModel plain(LoadScenario("maze_07"), Noisy(0.0, 0.0, 0.05));
  const WorldModel noisy(LoadScenario("maze_07"), Noisy(0.0, 0.3, 0.05));
  for (std::uint64_t seed : {1, 2, 3}) {
    WorldState a = plain.MakeState(), b = noisy.MakeState();
    plain.Reset(seed, 0, &a);
    noisy.Reset(seed, 0, &b);
    REQUIRE(a.lidar_ranges == b.lidar_ranges);
    Eigen::MatrixX3d act = Eigen::MatrixX3d::Constant(plain.num_agents(), 3, 0.5);
    for (int k = 0; k < 50; ++k) {
      plain.Step(act, &a);
      noisy.Step(act, &b);
      REQUIRE(a.moving_center == b.moving_center);
    }
  }
  // The jitter stream is not the phase stream: with jitter the phases at reset stay the same
  // (unless a jittered start forces a redraw, which these seeds do not).
  const WorldModel jittered(LoadScenario("maze_07"), Noisy(0.3, 0.0, 0.0));
  for (std::uint64_t seed : {1, 2, 3}) {
    WorldState a = plain.MakeState(), b = jittered.MakeState();
    plain.Reset(seed, 0, &a);
    jittered.Reset(seed, 0, &b);
    CHECK(a.moving_center == b.moving_center);
    CHECK(a.start != b.start);
  }
}

TEST_CASE("start_jitter and command_sigma are parsed, written, and rejected out of range", "[env][config][noise]") {
  const SimConfig c = ParseSimConfig(R"({"start_jitter": 0.4, "uav": {"command_sigma": 0.15}})", "sim.json");
  CHECK(c.start_jitter == 0.4);
  CHECK(c.uav.command_sigma == 0.15);
  CHECK(SimConfig{}.start_jitter == 0.0);
  CHECK(SimConfig{}.uav.command_sigma == 0.0);
  const SimConfig back = ParseSimConfig(SimConfigToJson(c), "round.json");
  CHECK(back.start_jitter == 0.4);
  CHECK(back.uav.command_sigma == 0.15);

  for (const char* bad : {R"({"start_jitter": -0.1})", R"({"start_jitter": 5.5})", R"({"start_jitter": "1"})",
                          R"({"start_jitter": null})"}) {
    INFO(bad);
    REQUIRE_THROWS_WITH(ParseSimConfig(bad, "sim.json"), Catch::Contains("sim.json: /start_jitter: expected a number"));
  }
  for (const char* bad : {R"({"uav": {"command_sigma": -1e-9}})", R"({"uav": {"command_sigma": 1.01}})",
                          R"({"uav": {"command_sigma": true}})", R"({"uav": {"command_sigma": [0.1]}})"}) {
    INFO(bad);
    REQUIRE_THROWS_WITH(ParseSimConfig(bad, "sim.json"),
                        Catch::Contains("sim.json: /uav/command_sigma: expected a number"));
  }
  REQUIRE_THROWS_WITH(ParseSimConfig(R"({"start_jitter": 6})", "sim.json"),
                      Catch::Contains("/start_jitter: expected a number in [0, 5], got 6"));

  // A config built in code is checked by the model.
  const Scenario arena = coopnav::test::Arena("", coopnav::test::kOneAgentPair);
  REQUIRE_THROWS_WITH(WorldModel(arena, Noisy(-0.5, 0, 0)), Catch::Contains("sim.start_jitter"));
  REQUIRE_THROWS_WITH(WorldModel(arena, Noisy(NAN, 0, 0)), Catch::Contains("sim.start_jitter: expected a finite number"));
  REQUIRE_THROWS_WITH(WorldModel(arena, Noisy(0, 2.0, 0)), Catch::Contains("sim.uav.command_sigma"));
  REQUIRE_THROWS_WITH(WorldModel(arena, Noisy(0, INFINITY, 0)), Catch::Contains("sim.uav.command_sigma: expected a finite"));
}
