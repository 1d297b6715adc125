#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "intervention/test_util.hpp"

using namespace coopnav;
using namespace coopnav::test;

TEST_CASE("DirectionalClearance is the free length of the body corridor, wrapping at 0", "[obs][scan_geometry]") {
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

TEST_CASE("GoalInSight: a goal beyond the LiDAR range is in sight only with sight_beyond_range", "[obs][scan_geometry]") {
  std::vector<float> ranges(500, 12.0f);  // nothing within 12 m
  const double angle = 0.37;               // between rays 29 (0.3644) and 30 (0.3770)
  const Eigen::Vector2d far = 20.0 * Eigen::Vector2d(std::cos(angle), std::sin(angle));
  const Eigen::Vector2d near = 5.0 * Eigen::Vector2d(std::cos(angle), std::sin(angle));
  InterventionConfig c;
  REQUIRE_FALSE(c.schedule.sight_beyond_range);  // the rule of every run before the field existed
  // The free corridor reads 12 cos(delta) of its outermost ray (|sin delta| < 0.5 / 12): < 12.
  CHECK(DirectionalClearance(ranges.data(), 500, angle, c) < 12.0);
  CHECK(DirectionalClearance(ranges.data(), 500, angle, c) >= 12.0 * std::cos(std::asin(0.5 / 12.0)));
  CHECK_FALSE(GoalInSight(ranges.data(), 500, 12.0, far, c));  // never, for a goal beyond the range
  CHECK(GoalInSight(ranges.data(), 500, 12.0, near, c));
  c.schedule.sight_beyond_range = true;
  CHECK(DirectionalClearance(ranges.data(), 500, angle, c.corridor.half_width, c.corridor.contact_half_width, 12.0) == 12.0);
  CHECK(GoalInSight(ranges.data(), 500, 12.0, far, c));
  CHECK(GoalInSight(ranges.data(), 500, 12.0, near, c));
  // A return inside the corridor hides both goals beyond it, with or without the switch.
  ranges[30] = 4.0f;
  for (const bool beyond : {false, true}) {
    c.schedule.sight_beyond_range = beyond;
    CHECK_FALSE(GoalInSight(ranges.data(), 500, 12.0, far, c));
    CHECK_FALSE(GoalInSight(ranges.data(), 500, 12.0, near, c));
    CHECK(GoalInSight(ranges.data(), 500, 12.0, 0.5 * near, c));  // 2.5 m, short of the return
  }
  // A noisy return just short of the range is a return: it still blocks a goal beyond it.
  ranges[30] = 11.98f;
  CHECK_FALSE(GoalInSight(ranges.data(), 500, 12.0, far, c));
}


TEST_CASE("OpeningDirections: the middle of a door, none all round or for a gap narrower than the body", "[obs][scan_geometry]") {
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

TEST_CASE("contact_half_width: a wall the UAV grazes blocks only the directions into it", "[obs][scan_geometry]") {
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
  CHECK(c.corridor.contact_half_width == 0.0);
  CHECK(DirectionalClearance(wall.data(), 500, east, 0.5, 0.0) == DirectionalClearance(wall.data(), 500, east, 0.5, 0.5));
  CHECK(DirectionalClearance(wall.data(), 500, east, c) == DirectionalClearance(wall.data(), 500, east, 0.5, 0.5));
  c.corridor.contact_half_width = 0.3;
  CHECK(DirectionalClearance(wall.data(), 500, east, c) == along);
}

TEST_CASE("contact_half_width off reproduces the one-width corridor exactly", "[obs][scan_geometry]") {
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

TEST_CASE("PassageSectors: the longest body corridor per sector, against DirectionalClearance", "[obs][scan_geometry]") {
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
