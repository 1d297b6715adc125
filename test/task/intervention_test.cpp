#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "coopnav/core/rng.hpp"
#include "coopnav/env/world.hpp"
#include "coopnav/task/intervention.hpp"
#include "coopnav/task/sensed_map.hpp"

using namespace coopnav;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRGoal = 2.0;

struct Sample {
  Eigen::Vector2d p;
  double goal_reading;
};

// Feeds a synthetic trajectory to a fresh memory + monitor; returns the OR of each flag over the
// run and the number of triggers.
struct RunResult {
  LocalOptimaFlags seen;
  int triggers = 0;
  int first_trigger = -1;
};

RunResult Run(const std::vector<Sample>& traj, const Eigen::Vector2d& goal, const InterventionConfig& config = {}) {
  MemoryConfig mc;
  VisitMemory memory({0.0, 0.0}, {20.0, 20.0}, mc);
  LocalOptimaMonitor monitor(config, mc.window);
  monitor.Reset();
  RunResult r;
  for (std::size_t t = 0; t < traj.size(); ++t) {
    const Eigen::Vector3d p(traj[t].p.x(), traj[t].p.y(), 1.8);
    if (t == 0)
      memory.Reset(p);
    else
      memory.Visit(p);
    const bool trig = monitor.Update((traj[t].p - goal).norm(), traj[t].goal_reading, memory, kRGoal);
    const LocalOptimaFlags& f = monitor.flags();
    r.seen.hover |= f.hover;
    r.seen.repeat |= f.repeat;
    r.seen.block |= f.block;
    r.seen.wander |= f.wander;
    r.seen.stall |= f.stall;
    if (trig) {
      if (r.first_trigger < 0) r.first_trigger = static_cast<int>(t);
      ++r.triggers;
    }
  }
  return r;
}

std::vector<Sample> Straight() {
  std::vector<Sample> t;
  for (int i = 0; i < 80; ++i) t.push_back({{1.0 + 0.2 * i, 10.0}, 1.0});
  return t;
}

}  // namespace

TEST_CASE("No local-optima condition holds on a straight flight to the goal", "[task][intervention]") {
  const RunResult r = Run(Straight(), {19.5, 10.0});
  CHECK_FALSE(r.seen.Any());
  CHECK(r.triggers == 0);
}

TEST_CASE("C_hover triggers on a UAV stuck in place, once the window is full", "[task][intervention]") {
  std::vector<Sample> t;
  for (int i = 0; i < 40; ++i) t.push_back({{5.0 + 0.01 * (i % 2), 5.0}, 1.0});
  const RunResult r = Run(t, {15.0, 5.0});
  CHECK(r.seen.hover);
  CHECK_FALSE(r.seen.repeat);
  CHECK_FALSE(r.seen.block);
  CHECK_FALSE(r.seen.wander);
  CHECK(r.first_trigger == 29);  // the 30th sample fills W = 30
}

TEST_CASE("C_repeat triggers on back-and-forth over the same cells", "[task][intervention]") {
  // Alternating between two cells 1 m apart: span 1 m (no hover), rho = 2 / 30.
  std::vector<Sample> t;
  for (int i = 0; i < 40; ++i) t.push_back({{i % 2 ? 5.5 : 4.5, 5.5}, 1.0});
  const RunResult r = Run(t, {15.0, 5.5});
  CHECK(r.seen.repeat);
  CHECK_FALSE(r.seen.hover);
  CHECK_FALSE(r.seen.block);
  CHECK_FALSE(r.seen.wander);
  CHECK(r.triggers >= 1);
}

TEST_CASE("C_block triggers near the goal behind a wall without progress", "[task][intervention]") {
  // Goal 3.5 m away behind a wall 0.6 m ahead (reading 0.05); sliding 9 <-> 11 m along it.
  std::vector<Sample> t;
  for (int i = 0; i < 60; ++i) {
    const int phase = i % 20;
    const double x = phase < 10 ? 9.0 + 0.2 * phase : 11.0 - 0.2 * (phase - 10);
    t.push_back({{x, 6.5}, 0.05});
  }
  const RunResult r = Run(t, {10.0, 10.0});
  CHECK(r.seen.block);
  CHECK_FALSE(r.seen.hover);
  CHECK_FALSE(r.seen.repeat);
  CHECK_FALSE(r.seen.wander);
  CHECK(r.triggers >= 1);
}

TEST_CASE("C_wander triggers on large-scale circling far from the goal", "[task][intervention]") {
  // An arc of radius 12 m around the goal at 0.2 m/step: span ~6 m, zero progress, no revisit.
  std::vector<Sample> t;
  for (int i = 0; i < 60; ++i) {
    const double a = 0.3 + 0.2 * i / 12.0;
    t.push_back({{0.1 + 12.0 * std::cos(a), 0.1 + 12.0 * std::sin(a)}, 1.0});
  }
  const RunResult r = Run(t, {0.1, 0.1});
  CHECK(r.seen.wander);
  CHECK_FALSE(r.seen.hover);
  CHECK_FALSE(r.seen.repeat);
  CHECK_FALSE(r.seen.block);
  CHECK(r.triggers >= 1);
}

TEST_CASE("C_stall (off by default) sees a small circle 4-8 m from the goal that S8's conditions miss", "[task][intervention]") {
  // A circle of radius 0.75 m (span 1.5 m > hover_span) centred 7 m from the goal (beyond
  // block_distance, short of wander_distance), 0.25 m/step: three or four 1 m cells entered in
  // turn, so rho = unique / entries stays >= 0.35 once the window holds a few laps.
  std::vector<Sample> t;
  const Eigen::Vector2d c(10.5, 10.5), goal(17.5, 10.5);
  for (int i = 0; i < 120; ++i) {
    const double a = 0.25 * i / 0.75;
    t.push_back({c + 0.75 * Eigen::Vector2d(std::cos(a), std::sin(a)), 0.5});
  }
  const RunResult off = Run(t, goal);
  CHECK_FALSE(off.seen.Any());
  CHECK(off.triggers == 0);
  InterventionConfig config;
  config.stall = true;
  const RunResult on = Run(t, goal, config);
  CHECK(on.seen.stall);
  CHECK(on.first_trigger == 29);  // mean progress over the first full window is ~0
  // A straight flight to the goal makes progress: C_stall stays off.
  CHECK_FALSE(Run(Straight(), {19.5, 10.0}, config).seen.Any());
}

TEST_CASE("No trigger inside the goal neighbourhood", "[task][intervention]") {
  std::vector<Sample> t;
  for (int i = 0; i < 40; ++i) t.push_back({{5.0, 5.0}, 1.0});
  const RunResult r = Run(t, {7.3, 5.0});  // d = 2.3 < r_goal + 0.5
  CHECK(r.seen.hover);
  CHECK(r.triggers == 0);
}

TEST_CASE("LocalOptimaMonitor timer and cooldown", "[task][intervention]") {
  MemoryConfig mc;
  VisitMemory memory({0.0, 0.0}, {20.0, 20.0}, mc);
  InterventionConfig config;
  LocalOptimaMonitor monitor(config, mc.window);
  monitor.Reset();
  memory.Reset({5.0, 5.0, 1.8});
  std::vector<int> triggers;
  int active_steps = 0;
  for (int k = 1; k <= 100; ++k) {
    if (k > 1) memory.Visit({5.0, 5.0, 1.8});
    if (monitor.Update(10.0, 1.0, memory, kRGoal)) triggers.push_back(k);
    if (k <= 55) active_steps += monitor.active() ? 1 : 0;
  }
  // First trigger when the window fills (update 30); 15 overridden steps; 10 of cooldown.
  REQUIRE(triggers.size() >= 2);
  CHECK(triggers[0] == 30);
  CHECK(triggers[1] == 30 + 15 + 10 + 1);
  CHECK(active_steps == 15);

  SECTION("disabled: the same pacing of the penalty, never an override") {
    InterventionConfig off;
    off.enabled = false;
    LocalOptimaMonitor m2(off, mc.window);
    m2.Reset();
    int trig = 0, active = 0;
    for (int k = 1; k <= 100; ++k) {
      trig += m2.Update(10.0, 1.0, memory, kRGoal) ? 1 : 0;
      active += m2.active() ? 1 : 0;
    }
    CHECK(trig == 3);  // updates 30, 56, 82
    CHECK(active == 0);
  }
}

TEST_CASE("Task-aware hold keeps the override running until released or max_override", "[task][intervention]") {
  MemoryConfig mc;
  VisitMemory memory({0.0, 0.0}, {20.0, 20.0}, mc);
  memory.Reset({5.0, 5.0, 1.8});
  InterventionConfig config;
  config.max_override = 40;
  // Held at every step: the first override (level 1, 15 steps) runs to max_override = 40 steps.
  LocalOptimaMonitor monitor(config, mc.window);
  monitor.Reset();
  int active_steps = 0, first = -1;
  for (int k = 1; k <= 120; ++k) {
    if (k > 1) memory.Visit({5.0, 5.0, 1.8});
    const bool hold = monitor.active();
    if (monitor.Update(10.0, 1.0, memory, kRGoal, hold) && first < 0) first = k;
    if (first > 0 && k <= first + 50) active_steps += monitor.active() ? 1 : 0;
  }
  CHECK(first == 30);
  CHECK(active_steps == 40);

  SECTION("released early: the hold does not outlive a Release") {
    LocalOptimaMonitor m2(config, mc.window);
    m2.Reset();
    int active = 0;
    for (int k = 1; k <= 60; ++k) {
      m2.Update(10.0, 1.0, memory, kRGoal, m2.active());
      if (k == 50) m2.Release();
      active += m2.active() ? 1 : 0;
    }
    CHECK(active == 50 - 30);  // updates 30..49 active, released at 50
    CHECK(m2.cooldown() == config.cooldown - 10);
  }
  SECTION("disabled: hold never extends the penalty pacing") {
    InterventionConfig off = config;
    off.enabled = false;
    LocalOptimaMonitor m3(off, mc.window);
    m3.Reset();
    int trig = 0;
    for (int k = 1; k <= 100; ++k) trig += m3.Update(10.0, 1.0, memory, kRGoal, true) ? 1 : 0;
    CHECK(trig == 3);  // updates 30, 56, 82, as without hold
  }
}

TEST_CASE("DirectionalClearance is the free length of the body corridor, wrapping at 0", "[task][intervention]") {
  std::vector<float> ranges(500, 12.0f);
  // Ray 5 (3.6 degrees) hits at 2 m: 0.126 m to the side, inside a 0.5 m half width.
  ranges[5] = 2.0f;
  CHECK(DirectionalClearance(ranges.data(), 500, 0.0, 0.5, 0.5) == Approx(2.0 * std::cos(2 * kPi * 5 / 500)));
  CHECK(DirectionalClearance(ranges.data(), 500, kPi / 2, 0.5, 0.5) == Approx(12.0).epsilon(1e-3));
  // A hit 1 m away at 45 degrees is 0.71 m to the side: outside the corridor.
  ranges[62] = 1.0f;
  CHECK(DirectionalClearance(ranges.data(), 500, 0.0, 0.5, 0.5) == Approx(2.0 * std::cos(2 * kPi * 5 / 500)));
  ranges[495] = 1.0f;  // -3.6 degrees
  CHECK(DirectionalClearance(ranges.data(), 500, 0.0, 0.5, 0.5) == Approx(std::cos(2 * kPi * 5 / 500)));
  CHECK(DirectionalClearance(ranges.data(), 500, 2 * kPi - 0.01, 0.5, 0.5) == Approx(std::cos(2 * kPi * 5 / 500 - 0.01)));
}

TEST_CASE("GoalInSight: a goal beyond the LiDAR range is in sight only with sight_beyond_range", "[task][intervention]") {
  std::vector<float> ranges(500, 12.0f);  // nothing within 12 m
  const double angle = 0.37;               // between rays 29 (0.3644) and 30 (0.3770)
  const Eigen::Vector2d far = 20.0 * Eigen::Vector2d(std::cos(angle), std::sin(angle));
  const Eigen::Vector2d near = 5.0 * Eigen::Vector2d(std::cos(angle), std::sin(angle));
  InterventionConfig c;
  REQUIRE_FALSE(c.sight_beyond_range);  // the rule of every run before the field existed
  // The free corridor reads 12 cos(delta) of its outermost ray (|sin delta| < 0.5 / 12): < 12.
  CHECK(DirectionalClearance(ranges.data(), 500, angle, c) < 12.0);
  CHECK(DirectionalClearance(ranges.data(), 500, angle, c) >= 12.0 * std::cos(std::asin(0.5 / 12.0)));
  CHECK_FALSE(GoalInSight(ranges.data(), 500, 12.0, far, c));  // never, for a goal beyond the range
  CHECK(GoalInSight(ranges.data(), 500, 12.0, near, c));
  c.sight_beyond_range = true;
  CHECK(DirectionalClearance(ranges.data(), 500, angle, c.half_width, c.contact_half_width, 12.0) == 12.0);
  CHECK(GoalInSight(ranges.data(), 500, 12.0, far, c));
  CHECK(GoalInSight(ranges.data(), 500, 12.0, near, c));
  // A return inside the corridor hides both goals beyond it, with or without the switch.
  ranges[30] = 4.0f;
  for (const bool beyond : {false, true}) {
    c.sight_beyond_range = beyond;
    CHECK_FALSE(GoalInSight(ranges.data(), 500, 12.0, far, c));
    CHECK_FALSE(GoalInSight(ranges.data(), 500, 12.0, near, c));
    CHECK(GoalInSight(ranges.data(), 500, 12.0, 0.5 * near, c));  // 2.5 m, short of the return
  }
  // A noisy return just short of the range is a return: it still blocks a goal beyond it.
  ranges[30] = 11.98f;
  CHECK_FALSE(GoalInSight(ranges.data(), 500, 12.0, far, c));
}

namespace {
// Exact ranges of 500 rays from the origin to a wall x = 2 (y in [-8, 8]) with a door at
// y in [door_low, door_high], everything else free within 12 m.
std::vector<float> DoorRanges(double door_low, double door_high) {
  std::vector<float> r(500, 12.0f);
  for (int i = 0; i < 500; ++i) {
    const double a = 2 * kPi * i / 500;
    if (std::cos(a) <= 1e-9) continue;
    const double d = 2.0 / std::cos(a), y = d * std::sin(a);
    if (d < 12.0 && std::abs(y) <= 8.0 && (y < door_low || y > door_high)) r[i] = static_cast<float>(d);
  }
  return r;
}
// A visit memory over [-10, 10]^2 that has seen only the origin.
VisitMemory FreshMemoryAtOrigin() {
  VisitMemory memory({-10.0, -10.0}, {10.0, 10.0}, MemoryConfig{});
  memory.Reset(Eigen::Vector3d(0, 0, 1.8));
  return memory;
}
}  // namespace

TEST_CASE("OpeningDirections: the middle of a door, none all round or for a gap narrower than the body", "[task][intervention]") {
  // A 1.4 m door 2 m east, y in [0.5, 1.9]: its middle (2, 1.2), 30.96 degrees, up to the
  // ray spacing (0.72 degrees) at its edges.
  const std::vector<float> door = DoorRanges(0.5, 1.9);
  std::vector<double> angles;
  OpeningDirections(door.data(), 500, 6.0, 1.0, &angles);
  // Two runs of deep rays: the door, and the open west half bounded by the wall's ends.
  REQUIRE(angles.size() == 2);
  CHECK(angles[0] == Approx(std::atan2(1.2, 2.0)).margin(0.02));
  // The wall ends' chord middle (2, 0) lies behind that run: its angular middle instead, west.
  CHECK(std::abs(std::remainder(angles[1] - kPi, 2 * kPi)) < 0.02);
  // A 0.8 m gap is narrower than a 1.0 m body corridor: only the west half is left.
  const std::vector<float> slit = DoorRanges(0.5, 1.3);
  std::vector<double> found;
  OpeningDirections(slit.data(), 500, 6.0, 1.0, &found);
  CHECK(found.size() == 1);
  // Nothing nearer than the depth: open all round, no opening.
  const std::vector<float> open(500, 12.0f);
  OpeningDirections(open.data(), 500, 6.0, 1.0, &found);
  CHECK(found.empty());
  // A run across ray 0 is one opening, not two.
  std::vector<float> wrap(500, 3.0f);
  for (int i = 490; i < 500; ++i) wrap[i] = 12.0f;
  for (int i = 0; i < 10; ++i) wrap[i] = 12.0f;
  std::vector<double> across;
  OpeningDirections(wrap.data(), 500, 6.0, 0.5, &across);
  REQUIRE(across.size() == 1);
  CHECK(std::abs(std::remainder(across[0], 2 * kPi)) < 0.01);  // rays 489 and 10 bound it: half a ray off 0
}

TEST_CASE("openings: the escape flies through a door no uniform direction passes", "[task][intervention]") {
  const std::vector<float> door = DoorRanges(0.5, 1.9);
  const VisitMemory memory = FreshMemoryAtOrigin();
  InterventionConfig c;
  REQUIRE_FALSE(c.openings);
  const Eigen::Vector2d goal(10.0, 1.2);  // beyond the wall
  EscapeChoice off, on;
  ChooseEscapeDirection(Eigen::Vector2d::Zero(), memory, door.data(), 500, 12.0, Eigen::Vector2d::Zero(), c, &off, goal);
  REQUIRE(off.candidates.size() == 16);
  for (int k = 0; k <= 2; ++k) CHECK(off.candidates[k].clearance < 3.0);  // 0, 22.5, 45 degrees end at the wall
  c.openings = true;
  ChooseEscapeDirection(Eigen::Vector2d::Zero(), memory, door.data(), 500, 12.0, Eigen::Vector2d::Zero(), c, &on, goal);
  REQUIRE(on.candidates.size() == 17);  // the door; the open west half lies away from the goal
  // The uniform candidates and the dead-end test are unchanged; the door's direction wins.
  for (int k = 0; k < 16; ++k) {
    CHECK(on.candidates[k].angle == off.candidates[k].angle);
    CHECK(on.candidates[k].score == off.candidates[k].score);
  }
  CHECK(on.num_blocked == off.num_blocked);
  CHECK(on.candidates[16].angle == Approx(std::atan2(1.2, 2.0)).margin(0.02));
  CHECK(on.candidates[16].clearance > 10.0);
  // It outscores every uniform direction towards the wall (in a fresh memory, clear novel ways
  // along the wall score as high: the clearance horizon caps them all at 4 m).
  for (int k = 0; k <= 2; ++k) CHECK(on.candidates[16].score > off.candidates[k].score + 0.5);
}

namespace {
// Exact ranges of 500 rays from the origin to the walls y = north (if > 0) and x = -west (if > 0),
// capped at 12 m.
std::vector<float> WallRanges(double north, double west) {
  std::vector<float> r(500, 12.0f);
  for (int i = 0; i < 500; ++i) {
    const double a = 2 * kPi * i / 500;
    double d = 12.0;
    if (north > 0 && std::sin(a) > 1e-9) d = std::min(d, north / std::sin(a));
    if (west > 0 && std::cos(a) < -1e-9) d = std::min(d, west / -std::cos(a));
    r[i] = static_cast<float>(d);
  }
  return r;
}
}  // namespace

TEST_CASE("contact_half_width: a wall the UAV grazes blocks only the directions into it", "[task][intervention]") {
  // A wall 0.302 m north of the centre: the 0.3 m body nearly touches it.
  const std::vector<float> wall = WallRanges(0.302, 0.0);
  const double east = 0.0, north = kPi / 2, south = 3 * kPi / 2;
  // One 0.5 m width for every hit (contact_half_width off): flying along the wall reads ~0 m,
  // flying into it 0.302 m, so "into the wall" scores as the clearer way.
  CHECK(DirectionalClearance(wall.data(), 500, east, 0.5, 0.5) < 0.01);
  CHECK(DirectionalClearance(wall.data(), 500, north, 0.5, 0.5) == Approx(0.302).margin(1e-4));
  // With the body's 0.3 m as contact width, a hit beside the path counts only if passing it comes
  // more than 0.2 m nearer than it is now: along the wall, the first is the hit at r > 0.502 m,
  // sqrt(0.502^2 - 0.302^2) = 0.401 m on (the nearest ray a little farther).
  const double along = DirectionalClearance(wall.data(), 500, east, 0.5, 0.3);
  CHECK(along >= std::sqrt(0.502 * 0.502 - 0.302 * 0.302) - 1e-4);
  CHECK(along < 0.45);
  CHECK(DirectionalClearance(wall.data(), 500, north, 0.5, 0.3) == Approx(0.302).margin(1e-4));
  CHECK(DirectionalClearance(wall.data(), 500, south, 0.5, 0.3) == Approx(12.0).epsilon(1e-3));
  // The config overload reads the two widths; contact_half_width 0 means half_width.
  InterventionConfig c;
  CHECK(c.contact_half_width == 0.0);
  CHECK(DirectionalClearance(wall.data(), 500, east, 0.5, 0.0) == DirectionalClearance(wall.data(), 500, east, 0.5, 0.5));
  CHECK(DirectionalClearance(wall.data(), 500, east, c) == DirectionalClearance(wall.data(), 500, east, 0.5, 0.5));
  c.contact_half_width = 0.3;
  CHECK(DirectionalClearance(wall.data(), 500, east, c) == along);
}

TEST_CASE("contact_half_width off reproduces the one-width corridor exactly", "[task][intervention]") {
  // The rule of every run before contact_half_width existed, written out again.
  const auto one_width = [](const std::vector<float>& ranges, double angle, double half_width) {
    double m = std::numeric_limits<double>::infinity();
    const int n = static_cast<int>(ranges.size());
    for (int i = 0; i < n; ++i) {
      const double delta = std::remainder(2 * kPi * i / n - angle, 2 * kPi);
      if (std::abs(delta) >= 2 * kPi / 4) continue;
      const double r = ranges[i];
      if (r * std::abs(std::sin(delta)) < half_width) m = std::min(m, r * std::cos(delta));
    }
    return std::isfinite(m) ? m : 0.0;
  };
  Rng rng(11);
  InterventionConfig off;  // contact_half_width 0
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<float> ranges(500);
    for (float& r : ranges) {
      const double u = rng.Uniform();
      r = u < 0.05 ? 0.0f : u < 0.15 ? 12.0f : static_cast<float>(12.0 * rng.Uniform());
    }
    const double angle = 2 * kPi * rng.Uniform();
    INFO("trial " << trial);
    CHECK(DirectionalClearance(ranges.data(), 500, angle, off) == one_width(ranges, angle, 0.5));
    CHECK(DirectionalClearance(ranges.data(), 500, angle, 0.5, 0.0) == one_width(ranges, angle, 0.5));
    CHECK(DirectionalClearance(ranges.data(), 500, angle, 0.5, 0.9) == one_width(ranges, angle, 0.5));
  }
}

TEST_CASE("contact_half_width: in a corner the escape leaves through the open quadrant", "[task][intervention]") {
  // Walls 0.302 m north and 0.305 m west, as where a maze_07 UAV stayed in contact for 150
  // overridden steps. Every way out (south-east) is then ~0 m under the one-width rule.
  const std::vector<float> corner = WallRanges(0.302, 0.305);
  const double south_east = 7 * kPi / 4;
  CHECK(DirectionalClearance(corner.data(), 500, south_east, 0.5, 0.5) < 0.1);
  CHECK(DirectionalClearance(corner.data(), 500, south_east, 0.5, 0.3) == Approx(12.0).epsilon(1e-3));
  MemoryConfig mc;
  VisitMemory memory({0.0, 0.0}, {40.0, 40.0}, mc);
  memory.Reset({20.0, 20.0, 1.8});
  InterventionConfig c;
  c.contact_half_width = 0.3;
  EscapeChoice choice;
  ChooseEscapeDirection({20.0, 20.0}, memory, corner.data(), 500, 12.0, Eigen::Vector2d(-0.05, 0.05), c, &choice,
                        Eigen::Vector2d(1.0, -0.5));
  const double a = choice.angle();
  INFO("chosen angle " << a * 180 / kPi << " deg");
  CHECK(a > 3 * kPi / 2 - 1e-9);  // between south and east: away from both walls
  CHECK(a < 2 * kPi);
  CHECK(choice.candidates[choice.best].clearance > 1.0);
}

namespace {
// Ranges: `open_range` inside the angular interval [lo, hi] (radians, may wrap), `blocked` else.
std::vector<float> Ranges(double lo, double hi, float open_range, float blocked) {
  std::vector<float> r(500);
  for (int i = 0; i < 500; ++i) {
    double a = 2 * kPi * i / 500;
    double rel = std::fmod(a - lo + 4 * kPi, 2 * kPi);
    r[i] = rel <= std::fmod(hi - lo + 4 * kPi, 2 * kPi) ? open_range : blocked;
  }
  return r;
}
}  // namespace

TEST_CASE("Escape direction avoids visited cells", "[task][intervention]") {
  MemoryConfig mc;
  VisitMemory memory({0.0, 0.0}, {20.0, 20.0}, mc);
  const Eigen::Vector2d p(10.5, 10.5);
  memory.Reset({p.x(), p.y(), 1.8});
  // Every cell within 4.5 m visited, except those straight below (-y).
  for (int ix = 5; ix <= 15; ++ix)
    for (int iy = 5; iy <= 15; ++iy) {
      const Eigen::Vector2d c(ix + 0.5, iy + 0.5);
      if (ix == 10 && iy < 10) continue;
      if ((c - p).norm() <= 4.6) memory.Visit({c.x(), c.y(), 1.8});
    }
  const std::vector<float> open(500, 12.0f);
  EscapeChoice choice;
  ChooseEscapeDirection(p, memory, open.data(), 500, 12.0, Eigen::Vector2d::Zero(), InterventionConfig{}, &choice);
  CHECK_FALSE(choice.dead_end);
  CHECK(choice.best == 12);  // 270 degrees
  CHECK(choice.angle() == Approx(1.5 * kPi));
}

TEST_CASE("Novelty probes read the cells under a disk: a path along a cell boundary is not new beside it",
          "[task][intervention]") {
  MemoryConfig mc;
  VisitMemory memory({0.0, 0.0}, {20.0, 20.0}, mc);
  // Came along y = 10.0 (the boundary between cell rows 9 and 10) from x = 2 to 12; now 0.2 m
  // below it, in the never-visited row 9.
  memory.Reset({2.0, 10.0, 1.8});
  for (double x = 2.2; x <= 12.0; x += 0.2) memory.Visit({x, 10.0, 1.8});
  const std::vector<float> open(500, 12.0f);
  const Eigen::Vector2d p(12.0, 9.8);
  const int back = 8;  // 180 degrees: straight back along the path
  EscapeChoice footprint, centre;
  ChooseEscapeDirection(p, memory, open.data(), 500, 12.0, Eigen::Vector2d::Zero(), InterventionConfig{}, &footprint);
  InterventionConfig point;
  point.probe_radius = 0.0;
  ChooseEscapeDirection(p, memory, open.data(), 500, 12.0, Eigen::Vector2d::Zero(), point, &centre);
  CHECK(centre.candidates[back].novelty == Approx(1.0));  // the centre cells (row 9) look new
  CHECK(footprint.candidates[back].novelty < 0.5);        // the disk sees row 10, visited
  CHECK(std::cos(footprint.angle()) > -0.9);              // so the escape does not fly back
}

TEST_CASE("Goal-regress term: in open space the escape does not fly away from the goal", "[task][intervention]") {
  MemoryConfig mc;
  VisitMemory memory({0.0, 0.0}, {20.0, 20.0}, mc);
  memory.Reset({10.5, 10.5, 1.8});
  const std::vector<float> open(500, 12.0f);
  const Eigen::Vector2d goal_dir(-1.0, 0.0);  // goal at 180 degrees
  EscapeChoice with, without;
  ChooseEscapeDirection({10.5, 10.5}, memory, open.data(), 500, 12.0, Eigen::Vector2d::Zero(), InterventionConfig{},
                        &with, goal_dir);
  // Without a goal every fresh candidate ties and the first (0 degrees, away from the goal) wins.
  ChooseEscapeDirection({10.5, 10.5}, memory, open.data(), 500, 12.0, Eigen::Vector2d::Zero(), InterventionConfig{},
                        &without);
  CHECK(without.best == 0);
  CHECK(std::cos(with.angle()) <= 1e-9);  // not away from the goal
  CHECK(with.candidates[0].penalty == Approx(InterventionConfig{}.goal_regress));
  CHECK(with.candidates[8].penalty == Approx(0.0));
  // The dead-end mode (w_r = 0) ignores it.
  InterventionConfig dead;
  dead.dead_end_count = 0;
  EscapeChoice d;
  ChooseEscapeDirection({10.5, 10.5}, memory, open.data(), 500, 12.0, Eigen::Vector2d::Zero(), dead, &d, goal_dir);
  CHECK(d.dead_end);
  CHECK(d.candidates[0].score == Approx(d.candidates[8].score));
}

TEST_CASE("Escape direction avoids walls and backtracking", "[task][intervention]") {
  MemoryConfig mc;
  VisitMemory memory({0.0, 0.0}, {20.0, 20.0}, mc);
  // Came along y = 10.5 from x = 2 to 10.5, moving +x, against a wall ahead (+-60 degrees).
  memory.Reset({2.5, 10.5, 1.8});
  for (double x = 2.7; x <= 10.5; x += 0.2) memory.Visit({x, 10.5, 1.8});
  // A flat wall 0.6 m ahead (x = +0.6 relative), open elsewhere.
  std::vector<float> ranges(500, 12.0f);
  for (int i = 0; i < 500; ++i) {
    const double c = std::cos(2 * kPi * i / 500);
    if (c > 0.05) ranges[i] = static_cast<float>(std::min(12.0, 0.6 / c));
  }
  EscapeChoice choice;
  ChooseEscapeDirection({10.5, 10.5}, memory, ranges.data(), 500, 12.0, {8.0, 0.0}, InterventionConfig{}, &choice);
  const EscapeCandidate& best = choice.candidates[choice.best];
  CHECK(best.clearance > 1.5);                  // not into the wall
  CHECK(std::cos(best.angle) < 0.5);            // not ahead
  CHECK(std::cos(best.angle) > -0.9);           // not straight back over the visited cells
  CHECK_FALSE(choice.dead_end);
}

TEST_CASE("Dead-end mode picks the open side", "[task][intervention]") {
  MemoryConfig mc;
  VisitMemory memory({0.0, 0.0}, {20.0, 20.0}, mc);
  // In a pocket: walls 0.8 m away all around except the way in (135-225 degrees), which has
  // been visited; the agent moved +x into the pocket.
  memory.Reset({5.5, 10.5, 1.8});
  for (double x = 5.7; x <= 10.5; x += 0.2) memory.Visit({x, 10.5, 1.8});
  const auto ranges = Ranges(3 * kPi / 4, 5 * kPi / 4, 12.0f, 0.8f);
  EscapeChoice choice;
  ChooseEscapeDirection({10.5, 10.5}, memory, ranges.data(), 500, 12.0, {5.0, 0.0}, InterventionConfig{}, &choice);
  CHECK(choice.dead_end);
  CHECK(choice.num_blocked == 15);  // the corridor of 0.5 m half width fits only at 180
  const double deg = choice.angle() * 180.0 / kPi;
  CHECK(deg >= 157.0);
  CHECK(deg <= 203.0);
}

TEST_CASE("OverrideAction flies at 0.8 of full speed and holds altitude", "[task][intervention]") {
  const InterventionConfig c;
  const Eigen::Vector3d a = OverrideAction(0.0, 1.5, 1.8, c);
  CHECK(a.x() == Approx(0.8));
  CHECK(a.y() == Approx(0.0).margin(1e-12));
  CHECK(a.z() == Approx(0.3));
  const Eigen::Vector3d b = OverrideAction(kPi / 2, 4.0, 1.8, c);
  CHECK(b.x() == Approx(0.0).margin(1e-12));
  CHECK(b.y() == Approx(0.8));
  CHECK(b.z() == Approx(-1.0));
}

TEST_CASE("opening_half_width: a door the default corridor reads blocked is flown with the body's corridor", "[task][intervention]") {
  // A 1.1 m door 2 m east, y in [0.5, 1.6]: seen from the origin its frame lies 0.49 m either side
  // of the line to its middle, inside the default 0.5 m corridor.
  const std::vector<float> door = DoorRanges(0.5, 1.6);
  const VisitMemory memory = FreshMemoryAtOrigin();
  InterventionConfig c;
  c.openings = true;
  REQUIRE(c.opening_half_width == 0.0);  // the corridor of every run before the field existed
  const Eigen::Vector2d goal(10.0, 1.05);
  EscapeChoice wide, body;
  ChooseEscapeDirection(Eigen::Vector2d::Zero(), memory, door.data(), 500, 12.0, Eigen::Vector2d::Zero(), c, &wide, goal);
  REQUIRE(wide.candidates.size() == 17);
  CHECK(wide.candidates[16].angle == Approx(std::atan2(1.05, 2.0)).margin(0.02));
  CHECK(wide.candidates[16].clearance < 2.5);  // ends at the frame
  c.opening_half_width = 0.35;                  // radius 0.3 m + the filter's 0.05 m margin
  ChooseEscapeDirection(Eigen::Vector2d::Zero(), memory, door.data(), 500, 12.0, Eigen::Vector2d::Zero(), c, &body, goal);
  REQUIRE(body.candidates.size() == 17);
  for (int k = 0; k < 16; ++k) CHECK(body.candidates[k].score == wide.candidates[k].score);  // uniform ones unchanged
  CHECK(body.candidates[16].clearance > 10.0);
  // Its score regains the novelty and clearance of the way through (in a fresh memory clear ways
  // along the wall score as high, as in the test above).
  CHECK(body.candidates[16].score > wide.candidates[16].score + 0.5);
  for (int k = 0; k <= 2; ++k) CHECK(body.candidates[16].score > body.candidates[k].score + 0.5);
  // A 0.6 m slit is narrower than the 0.7 m body corridor: no candidate through it.
  const std::vector<float> slit = DoorRanges(0.5, 1.1);
  EscapeChoice none;
  ChooseEscapeDirection(Eigen::Vector2d::Zero(), memory, slit.data(), 500, 12.0, Eigen::Vector2d::Zero(), c, &none, goal);
  CHECK(none.candidates.size() == 16);
}

TEST_CASE("PassageSectors: the longest body corridor per sector, against DirectionalClearance", "[task][intervention]") {
  // A 1.4 m door 2 m east (y in [0.5, 1.9]) lies in sector 0 (0-45 degrees): its nearest return
  // is the frame (~2 m), its passage reading the free length through the door.
  const std::vector<float> door = DoorRanges(0.5, 1.9);
  std::vector<Eigen::Vector2d> points;
  float passage[kNumSectors];
  PassageSectors(door.data(), 500, 12.0, 0.35, passage, &points);
  CHECK(passage[0] * 12.0 > 10.0);
  // Sector 7 (315-360 degrees) faces the wall without a door: blocked within ~2.9 m.
  CHECK(passage[7] * 12.0 < 3.0);
  // Sectors 2-5 face away from the wall: free to the range.
  for (int k = 2; k <= 5; ++k) CHECK(passage[k] == 1.0f);
  // The oracle: the same directions through DirectionalClearance (no_return = the range), on
  // random scans with returns and no-returns.
  Rng rng(7);
  std::vector<float> ranges(500);
  for (int trial = 0; trial < 50; ++trial) {
    for (float& r : ranges) r = rng.Uniform() < 0.3 ? 12.0f : static_cast<float>(rng.Uniform(0.2, 12.0));
    const double half_width = rng.Uniform(0.1, 0.8);
    PassageSectors(ranges.data(), 500, 12.0, half_width, passage, &points);
    for (int k = 0; k < kNumSectors; ++k) {
      double best = 0.0;
      for (int j = 0; j < kPassageDirections; ++j) {
        const double angle = 2 * kPi / kNumSectors * (k + (j + 0.5) / kPassageDirections);
        best = std::max(best, std::min(12.0, DirectionalClearance(ranges.data(), 500, angle, half_width, half_width, 12.0)));
      }
      INFO("trial " << trial << " sector " << k);
      CHECK(passage[k] * 12.0 == Approx(best).margin(1e-4));
    }
  }
}

namespace {

// A hand-made scan of a UAV at `p` in a dead end open towards -x: a wall 0.8 m ahead of `pocket`
// (+x) and walls 0.8 m to either side from 3 m behind it to that front wall; `open`: no returns
// at all (the UAV has left the structure). Fills agent 0's ranges and sector readings of `s`.
void PocketScan(const Eigen::Vector2d& p, const Eigen::Vector2d& pocket, bool open, const SimConfig& sim,
                WorldState* s) {
  const int rays = sim.lidar.num_rays;
  s->lidar_ranges.resize(1, rays);
  s->lidar_sectors.setOnes(1, kNumSectors);
  const Eigen::Vector2d q = p - pocket;  // the UAV in the pocket's frame
  for (int j = 0; j < rays; ++j) {
    const double a = 2.0 * kPi * j / rays, c = std::cos(a), sn = std::sin(a);
    double r = sim.lidar.range;
    if (!open) {
      if (c > 0.0) r = std::min(r, (0.8 - q.x()) / c);
      for (const double wall_y : {-0.8, 0.8}) {
        const double t = (wall_y - q.y()) / sn;
        const double x = q.x() + t * c;
        if (t > 0.0 && x >= -3.0 && x <= 0.8) r = std::min(r, t);
      }
    }
    s->lidar_ranges(0, j) = static_cast<float>(r);
    const int k = j * kNumSectors / rays;
    s->lidar_sectors(0, k) = std::min(s->lidar_sectors(0, k), static_cast<float>(r / sim.lidar.range));
  }
}

}  // namespace

TEST_CASE("TeamIntervention: a UAV stuck in a dead end triggers, escapes its open side for min_override steps, "
          "and is released with the goal in sight", "[task][intervention]") {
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
  REQUIRE(team.sensed_map(0) == nullptr);  // plan_cell = 0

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
        CHECK(action.x() == Approx(-ic.speed).margin(1e-9));  // straight out of the open side
        CHECK(action.y() == Approx(0.0).margin(1e-9));
        CHECK(team.dead_end(0));  // re-scored at every overridden step, in dead-end mode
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
  CHECK(team.monitor(0).flags().hover);
  CHECK(team.monitor(0).active());
  CHECK(team.escape(0).dead_end);  // 15 of the 16 directions read less than 1.5 m
  CHECK(team.escape(0).angle() == Approx(kPi));
  CHECK(team.dead_end(0));

  // The override flies the open side; the goal comes into sight once the UAV is out (3 steps
  // in), but a visible goal releases only after min_override overridden steps.
  for (int k = 1; k <= 3; ++k) CHECK(step(/*open=*/false).first);
  while (team.monitor(0).active() && overridden < 100) {
    CHECK(step(/*open=*/true).first);
    if (overridden < ic.min_override) CHECK(team.monitor(0).active());
  }
  CHECK(overridden == ic.min_override);
  CHECK(team.override_steps() == overridden);
  CHECK_FALSE(team.monitor(0).active());
  CHECK(team.monitor(0).cooldown() == ic.cooldown);
  // Released: the policy's command stands again.
  CHECK_FALSE(step(/*open=*/true).first);
  CHECK(team.override_steps() == ic.min_override);

  SECTION("the goal still hidden: the override is held past its duration, to max_override") {
    ic.max_override = 40;
    TeamIntervention held(ic, mc.window, sim);
    held.Resize(1, {0.0, 0.0}, {20.0, 20.0});
    s.position[0] = Eigen::Vector3d(pocket.x(), pocket.y(), sim.uav.takeoff_z);
    PocketScan(pocket, pocket, /*open=*/false, sim, &s);
    memory.Reset(s.position[0]);
    held.Reset(s);
    int steps = 0, first = -1;
    // Up to the end of the first override's cooldown (10 steps after max_override).
    for (int t = 1; t <= mc.window + ic.max_override + ic.cooldown; ++t) {
      Eigen::Vector3d action;
      steps += held.Override(0, s, memory, &action) ? 1 : 0;
      memory.Visit(s.position[0]);
      if (held.Diagnose(0, s, memory, Eigen::Vector2d::Zero()) && first < 0) first = t;
      if (first > 0 && t == first + ic.duration + 5) CHECK(held.monitor(0).active());  // past its duration
    }
    CHECK(first == mc.window);
    CHECK(steps == ic.max_override);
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

TEST_CASE("TeamIntervention: with plan_cell each agent's map takes its first scan at Reset", "[task][intervention]") {
  const SimConfig sim;
  const MemoryConfig mc;
  InterventionConfig ic;
  ic.plan_cell = 0.25;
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
