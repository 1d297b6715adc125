#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "intervention/test_util.hpp"

using namespace coopnav;
using namespace coopnav::test;

TEST_CASE("TeamIntervention: a UAV stuck in a dead end triggers, escapes its open side for min_override steps, "
          "and is released with the goal in sight", "[intervention]") {
  const SimConfig sim;
  const MemoryConfig mc;
  InterventionConfig ic;
  const Eigen::Vector2d pocket(5.0, 10.0);
  WorldState s;
  s.position = {Eigen::Vector3d(pocket.x(), pocket.y(), sim.uav.takeoff_z)};
  s.goal = {Eigen::Vector3d(pocket.x() + 10.0, pocket.y(), sim.uav.takeoff_z)};  // behind the front wall
  s.arrived = {0};
  PocketScan(pocket, pocket, /*open=*/false, sim, &s);
  VisitMemory memory({0.0, 0.0}, {20.0, 20.0}, mc);
  TeamIntervention team(ic, mc.window, sim);
  team.Resize(1, {0.0, 0.0}, {20.0, 20.0});
  memory.Reset(s.position[0]);
  team.Reset(s);
  REQUIRE(team.sensed_map(0) == nullptr);  // no planner

  // One step as NavEnv takes it: the override (or the policy's hovering), the scan after the step
  // (`open_after`: the UAV is out of the dead end, and flies the override's action), the diagnosis.
  int overridden = 0;
  bool scan_open = false;
  const auto step = [&](bool open_after) {
    Eigen::Vector3d action = Eigen::Vector3d::Zero();
    const bool over = team.Override(0, s, memory, &action);
    if (over) {
      ++overridden;
      if (!scan_open) {
        CHECK(action.x() == Approx(-ic.action.speed).margin(1e-9));  // straight out of the open side
        CHECK(action.y() == Approx(0.0).margin(1e-9));
        CHECK(team.trace(0).heading.dead_end);  // re-scored at every overridden step, in dead-end mode
      }
      if (open_after) s.position[0].head<2>() += action.head<2>() * sim.uav.v_max_xy * sim.dt;
    }
    PocketScan(s.position[0].head<2>(), pocket, open_after, sim, &s);
    scan_open = open_after;
    const Eigen::Vector2d moved = s.position[0].head<2>() - memory.window_positions().back();
    memory.Visit(s.position[0]);
    return std::make_pair(over, team.Diagnose(0, s, memory, moved));
  };

  // Hovering in the dead end: no override until the window of W steps fills and C_hover triggers.
  int trigger = -1;
  for (int t = 1; t <= 40 && trigger < 0; ++t) {
    const auto [over, triggered] = step(/*open=*/false);
    CHECK_FALSE(over);
    if (triggered) trigger = t;
  }
  CHECK(trigger == mc.window);
  CHECK(team.trace(0).flags.hover);
  CHECK(team.trace(0).active);
  CHECK(team.escape(0).dead_end);  // 15 of the 16 directions read less than 1.5 m
  CHECK(team.escape(0).angle() == Approx(kPi));
  CHECK(team.trace(0).heading.dead_end);

  // The override flies the open side; the goal comes into sight once the UAV is out (3 steps
  // in), but a visible goal releases only after min_override overridden steps.
  for (int k = 1; k <= 3; ++k) CHECK(step(/*open=*/false).first);
  while (team.trace(0).active && overridden < 100) {
    CHECK(step(/*open=*/true).first);
    if (overridden < ic.schedule.min_override) CHECK(team.trace(0).active);
  }
  CHECK(overridden == ic.schedule.min_override);
  CHECK(team.override_steps() == overridden);
  CHECK_FALSE(team.trace(0).active);
  CHECK(team.trace(0).cooldown == ic.schedule.cooldown);
  // Released: the policy's command stands again.
  CHECK_FALSE(step(/*open=*/true).first);
  CHECK(team.override_steps() == ic.schedule.min_override);

  SECTION("the goal still hidden: the override is held past its duration, to max_override") {
    ic.schedule.max_override = 40;
    TeamIntervention held(ic, mc.window, sim);
    held.Resize(1, {0.0, 0.0}, {20.0, 20.0});
    s.position[0] = Eigen::Vector3d(pocket.x(), pocket.y(), sim.uav.takeoff_z);
    PocketScan(pocket, pocket, /*open=*/false, sim, &s);
    memory.Reset(s.position[0]);
    held.Reset(s);
    int steps = 0, first = -1;
    // Up to the end of the first override's cooldown (10 steps after max_override).
    for (int t = 1; t <= mc.window + ic.schedule.max_override + ic.schedule.cooldown; ++t) {
      Eigen::Vector3d action;
      steps += held.Override(0, s, memory, &action) ? 1 : 0;
      memory.Visit(s.position[0]);
      if (held.Diagnose(0, s, memory, Eigen::Vector2d::Zero()) && first < 0) first = t;
      if (first > 0 && t == first + ic.schedule.duration + 5) CHECK(held.trace(0).active);  // past its duration
    }
    CHECK(first == mc.window);
    CHECK(steps == ic.schedule.max_override);
    CHECK(held.override_steps() == steps);
  }
  SECTION("a new episode starts without the last one's escape") {
    REQUIRE_FALSE(team.escape(0).candidates.empty());
    team.Reset(s);
    CHECK(team.escape(0).candidates.empty());
    CHECK_FALSE(team.escape(0).dead_end);
  }
  SECTION("arrived: never overridden, the monitor stopped") {
    s.arrived = {1};
    team.Reset(s);
    Eigen::Vector3d action;
    CHECK_FALSE(team.Override(0, s, memory, &action));
    CHECK_FALSE(team.Diagnose(0, s, memory, Eigen::Vector2d::Zero()));
    CHECK(team.override_steps() == 0);
  }
}

TEST_CASE("TeamIntervention: with a planner each agent's map takes its first scan at Reset", "[intervention]") {
  const SimConfig sim;
  const MemoryConfig mc;
  InterventionConfig ic;
  ic.planner = PlannerConfig{};
  const Eigen::Vector2d pocket(5.0, 10.0);
  WorldState s;
  s.position = {Eigen::Vector3d(pocket.x(), pocket.y(), sim.uav.takeoff_z)};
  s.goal = {Eigen::Vector3d(pocket.x() + 10.0, pocket.y(), sim.uav.takeoff_z)};
  s.arrived = {0};
  PocketScan(pocket, pocket, /*open=*/false, sim, &s);
  TeamIntervention team(ic, mc.window, sim);
  team.Resize(1, {0.0, 0.0}, {20.0, 20.0});
  team.Reset(s);
  REQUIRE(team.sensed_map(0) != nullptr);
  CHECK(team.sensed_map(0)->Occupied(pocket + Eigen::Vector2d(0.8, 0.0)));  // the front wall
  CHECK_FALSE(team.sensed_map(0)->Occupied(pocket + Eigen::Vector2d(-2.0, 0.0)));
}
