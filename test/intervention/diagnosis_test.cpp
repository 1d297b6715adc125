#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "intervention/test_util.hpp"

using namespace coopnav;
using namespace coopnav::test;

TEST_CASE("No local-optima condition holds on a straight flight to the goal", "[intervention]") {
  const RunResult r = Run(Straight(), {19.5, 10.0});
  CHECK_FALSE(r.seen.Any());
  CHECK(r.triggers == 0);
}

TEST_CASE("C_hover triggers on a UAV stuck in place, once the window is full", "[intervention]") {
  std::vector<Sample> t;
  for (int i = 0; i < 40; ++i) t.push_back({{5.0 + 0.01 * (i % 2), 5.0}, 1.0});
  const RunResult r = Run(t, {15.0, 5.0});
  CHECK(r.seen.hover);
  CHECK_FALSE(r.seen.repeat);
  CHECK_FALSE(r.seen.block);
  CHECK_FALSE(r.seen.wander);
  CHECK(r.first_trigger == 29);  // the 30th sample fills W = 30
}

TEST_CASE("C_repeat triggers on back-and-forth over the same cells", "[intervention]") {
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

TEST_CASE("C_block triggers near the goal behind a wall without progress", "[intervention]") {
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

TEST_CASE("C_wander triggers on large-scale circling far from the goal", "[intervention]") {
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

TEST_CASE("C_stall (off by default) sees a small circle 4-8 m from the goal that S8's conditions miss", "[intervention]") {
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
  config.diagnosis.stall = true;
  const RunResult on = Run(t, goal, config);
  CHECK(on.seen.stall);
  CHECK(on.first_trigger == 29);  // mean progress over the first full window is ~0
  // A straight flight to the goal makes progress: C_stall stays off.
  CHECK_FALSE(Run(Straight(), {19.5, 10.0}, config).seen.Any());
}

TEST_CASE("No trigger inside the goal neighbourhood", "[intervention]") {
  std::vector<Sample> t;
  for (int i = 0; i < 40; ++i) t.push_back({{5.0, 5.0}, 1.0});
  const RunResult r = Run(t, {7.3, 5.0});  // d = 2.3 < r_goal + 0.5
  CHECK(r.seen.hover);
  CHECK(r.triggers == 0);
}
