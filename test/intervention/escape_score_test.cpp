#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "intervention/test_util.hpp"

using namespace coopnav;
using namespace coopnav::test;

TEST_CASE("openings: the escape flies through a door no uniform direction passes", "[intervention]") {
  const std::vector<float> door = DoorRanges(0.5, 1.9);
  const VisitMemory memory = FreshMemoryAtOrigin();
  InterventionConfig c;
  REQUIRE_FALSE(c.escape.score.openings);
  const Eigen::Vector2d goal(10.0, 1.2);  // beyond the wall
  EscapeChoice off, on;
  ChooseEscapeDirection(Eigen::Vector2d::Zero(), memory, door.data(), 500, 12.0, Eigen::Vector2d::Zero(), c, &off, goal);
  REQUIRE(off.candidates.size() == 16);
  for (int k = 0; k <= 2; ++k) CHECK(off.candidates[k].clearance < 3.0);  // 0, 22.5, 45 degrees end at the wall
  c.escape.score.openings = OpeningsConfig{};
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

TEST_CASE("contact_half_width: in a corner the escape leaves through the open quadrant", "[intervention]") {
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
  c.corridor.contact_half_width = 0.3;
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

TEST_CASE("Escape direction avoids visited cells", "[intervention]") {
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
          "[intervention]") {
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
  point.escape.score.probes.radius = 0.0;
  ChooseEscapeDirection(p, memory, open.data(), 500, 12.0, Eigen::Vector2d::Zero(), point, &centre);
  CHECK(centre.candidates[back].novelty == Approx(1.0));  // the centre cells (row 9) look new
  CHECK(footprint.candidates[back].novelty < 0.5);        // the disk sees row 10, visited
  CHECK(std::cos(footprint.angle()) > -0.9);              // so the escape does not fly back
}

TEST_CASE("Goal-regress term: in open space the escape does not fly away from the goal", "[intervention]") {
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
  CHECK(with.candidates[0].penalty == Approx(InterventionConfig{}.escape.score.goal_regress));
  CHECK(with.candidates[8].penalty == Approx(0.0));
  // The dead-end mode (w_r = 0) ignores it.
  InterventionConfig dead;
  dead.escape.score.dead_end.count = 0;
  EscapeChoice d;
  ChooseEscapeDirection({10.5, 10.5}, memory, open.data(), 500, 12.0, Eigen::Vector2d::Zero(), dead, &d, goal_dir);
  CHECK(d.dead_end);
  CHECK(d.candidates[0].score == Approx(d.candidates[8].score));
}

TEST_CASE("Escape direction avoids walls and backtracking", "[intervention]") {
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

TEST_CASE("Dead-end mode picks the open side", "[intervention]") {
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

TEST_CASE("opening_half_width: a door the default corridor reads blocked is flown with the body's corridor", "[intervention]") {
  // A 1.1 m door 2 m east, y in [0.5, 1.6]: seen from the origin its frame lies 0.49 m either side
  // of the line to its middle, inside the default 0.5 m corridor.
  const std::vector<float> door = DoorRanges(0.5, 1.6);
  const VisitMemory memory = FreshMemoryAtOrigin();
  InterventionConfig c;
  c.escape.score.openings = OpeningsConfig{};
  REQUIRE(c.escape.score.openings->half_width == 0.0);  // the corridor of every run before the field existed
  const Eigen::Vector2d goal(10.0, 1.05);
  EscapeChoice wide, body;
  ChooseEscapeDirection(Eigen::Vector2d::Zero(), memory, door.data(), 500, 12.0, Eigen::Vector2d::Zero(), c, &wide, goal);
  REQUIRE(wide.candidates.size() == 17);
  CHECK(wide.candidates[16].angle == Approx(std::atan2(1.05, 2.0)).margin(0.02));
  CHECK(wide.candidates[16].clearance < 2.5);  // ends at the frame
  c.escape.score.openings->half_width = 0.35;                  // radius 0.3 m + the filter's 0.05 m margin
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
