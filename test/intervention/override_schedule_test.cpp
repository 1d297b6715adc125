#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "intervention/test_util.hpp"

using namespace coopnav;
using namespace coopnav::test;

TEST_CASE("OverrideSchedule timer and cooldown", "[intervention]") {
  MemoryConfig mc;
  VisitMemory memory({0.0, 0.0}, {20.0, 20.0}, mc);
  InterventionConfig config;
  Monitor monitor(config, mc.window);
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
    Monitor m2(off, mc.window);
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

TEST_CASE("Task-aware hold keeps the override running until released or max_override", "[intervention]") {
  MemoryConfig mc;
  VisitMemory memory({0.0, 0.0}, {20.0, 20.0}, mc);
  memory.Reset({5.0, 5.0, 1.8});
  InterventionConfig config;
  config.schedule.max_override = 40;
  // Held at every step: the first override (level 1, 15 steps) runs to max_override = 40 steps.
  Monitor monitor(config, mc.window);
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
    Monitor m2(config, mc.window);
    m2.Reset();
    int active = 0;
    for (int k = 1; k <= 60; ++k) {
      m2.Update(10.0, 1.0, memory, kRGoal, m2.active());
      if (k == 50) m2.Release();
      active += m2.active() ? 1 : 0;
    }
    CHECK(active == 50 - 30);  // updates 30..49 active, released at 50
    CHECK(m2.cooldown() == config.schedule.cooldown - 10);
  }
  SECTION("disabled: hold never extends the penalty pacing") {
    InterventionConfig off = config;
    off.enabled = false;
    Monitor m3(off, mc.window);
    m3.Reset();
    int trig = 0;
    for (int k = 1; k <= 100; ++k) trig += m3.Update(10.0, 1.0, memory, kRGoal, true) ? 1 : 0;
    CHECK(trig == 3);  // updates 30, 56, 82, as without hold
  }
}
