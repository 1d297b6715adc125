#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/env/lidar.hpp"
#include "coopnav/env/world.hpp"
#include "coopnav/obs/guided_blocks.hpp"
#include "coopnav/obs/layout.hpp"
#include "coopnav/obs/scan_geometry.hpp"

using namespace coopnav;

namespace {

constexpr double kPiRad = 3.14159265358979323846;
constexpr double kDeg = kPiRad / 180.0;

// ---- The door measurement --------------------------------------------------------------------
// A UAV at the origin; 2 m ahead along `heading` (the wall's normal) the near face of a 0.2 m
// wall (the mazes' thickness), 16 m long, with a 1.4 m door whose middle lies `offset` metres to
// the left of the UAV's line. Scanned by the simulator's own ray caster in an 80 m arena, so that
// nothing lies behind the door within the LiDAR's 12 m.
struct DoorScene {
  std::vector<float> ranges;    // (500) metres
  double plane_distance = 0.0;  // m, to the wall's near face along the direction of the door's middle
};

DoorScene ScanDoor(double offset, double heading) {
  Scenario sc;
  sc.bounds_min = {-40.0, -40.0, 0.0};
  sc.bounds_max = {40.0, 40.0, 3.0};
  const Eigen::Vector2d u(std::cos(heading), std::sin(heading)), v(-u.y(), u.x());  // normal, left
  const double half_door = 0.7, length = 8.0;
  for (const double side : {-1.0, 1.0}) {
    // This side's segment: lateral [offset + 0.7, offset + 8.7] to the left, mirrored to the right.
    const double lateral = offset + side * (half_door + 0.5 * length);
    const Eigen::Vector2d c = 2.1 * u + lateral * v;
    BoxObstacle b;
    b.center = {c.x(), c.y(), 1.5};
    b.size = {0.2, length, 3.0};
    b.yaw = heading;
    sc.boxes.push_back(b);
  }
  const LidarConfig lidar;  // 500 rays, 12 m
  const RayCaster caster(sc, lidar);
  DoorScene s;
  s.ranges.resize(lidar.num_rays);
  caster.CastRays(Eigen::Vector3d(0, 0, 1.9), 0, DynamicScene{}, s.ranges.data());
  s.plane_distance = std::hypot(2.0, offset);
  return s;
}

// Each ray's target: 1 = the door (its line meets the wall's near face inside the door: lateral
// offset 2 tan(delta) at the face, delta from the wall's normal, within [offset - 0.7,
// offset + 0.7]; those grazing a jamb read its side, 2.0-2.2 m away), 2 = the wall's face
// nearer than `reach` metres, 0 = neither.
std::vector<char> RayTargets(double offset, double heading, int num_rays, double reach) {
  std::vector<char> target(num_rays, 0);
  for (int i = 0; i < num_rays; ++i) {
    const double delta = std::remainder(2 * kPiRad * i / num_rays - heading, 2 * kPiRad);
    if (std::abs(delta) >= 0.5 * kPiRad) continue;
    const double lateral = 2.0 * std::tan(delta) - offset;  // from the door's middle
    if (std::abs(lateral) < 0.7)
      target[i] = 1;
    else if (std::abs(lateral) <= 8.7 && 2.0 / std::cos(delta) < reach)
      target[i] = 2;
  }
  return target;
}

// "Reads open": some sector holding a ray through the door (a door sector) reads at least
// halfway from the wall to what lies behind it, i.e. >= (plane + 0.5 (12 m - plane)) / 12, about
// 7 m, while every sector whose rays all meet the wall's face nearer than that (a wall sector)
// reads less: the wall. Halfway, because the frame and the jambs read 2.0-2.4 m and the empty
// space behind 12 m: any fraction from 0.1 to 0.9 gives the same verdicts (the measurement test
// checks 0.1 and 0.9). Sector k of m holds the rays i with floor(i m / 500) = k (S4's convention,
// FineLidarProfile's).
struct DoorVerdict {
  bool open = false;         // a door sector reads open
  bool walls_closed = true;  // every wall sector reads the wall
  bool reads_open() const { return open && walls_closed; }
};

DoorVerdict Judge(const DoorScene& s, double offset, double heading, const std::vector<float>& sectors,
                  double fraction = 0.5) {
  const int n = static_cast<int>(s.ranges.size()), m = static_cast<int>(sectors.size());
  const double range = 12.0;
  const double reach = s.plane_distance + fraction * (range - s.plane_distance);  // m
  const double threshold = reach / range;
  const std::vector<char> targets = RayTargets(offset, heading, n, reach);
  std::vector<char> door(m, 0), wall(m, 1);
  for (int i = 0; i < n; ++i) {
    const long long k = static_cast<long long>(i) * m / n;
    if (targets[i] == 1) door[k] = 1;
    if (targets[i] != 2) wall[k] = 0;
  }
  DoorVerdict v;
  for (int k = 0; k < m; ++k) {
    if (door[k] && sectors[k] >= threshold) v.open = true;
    if (wall[k] && sectors[k] >= threshold) v.walls_closed = false;
  }
  return v;
}

// The offsets and headings of the measurement: 13 lateral offsets of the door's middle in
// [-0.3, 0.3] m, and the wall turned through a full turn in 1 degree steps (every alignment of
// the sectors and of the 0.72-degree ray spacing with the door).
std::vector<double> DoorOffsets() {
  std::vector<double> o;
  for (int j = -6; j <= 6; ++j) o.push_back(0.05 * j);
  return o;
}

// A sector layout under test: `count` min-pooled sectors, or (count = 0) S4's 8 passage sectors.
std::vector<float> Readings(const DoorScene& s, int count, std::vector<Eigen::Vector2d>* points) {
  if (count == 0) {
    std::vector<float> passage(kNumSectors);
    PassageSectors(s.ranges.data(), static_cast<int>(s.ranges.size()), 12.0, 0.35, passage.data(), points);
    return passage;
  }
  std::vector<float> out(count);
  FineLidarProfile(s.ranges.data(), static_cast<int>(s.ranges.size()), 12.0, count, out.data());
  return out;
}

// Over every offset and heading: how many scenes read open, and at how many some wall sector
// read open.
struct DoorTally {
  int scenes = 0, open = 0, door_open = 0, wall_open = 0;
};

DoorTally MeasureDoor(int count, double fraction = 0.5) {
  DoorTally t;
  std::vector<Eigen::Vector2d> points;
  for (const double offset : DoorOffsets()) {
    for (int deg = 0; deg < 360; ++deg) {
      const double heading = deg * kDeg;
      const DoorScene s = ScanDoor(offset, heading);
      const DoorVerdict v = Judge(s, offset, heading, Readings(s, count, &points), fraction);
      ++t.scenes;
      t.open += v.reads_open();
      t.door_open += v.open;
      t.wall_open += !v.walls_closed;
    }
  }
  return t;
}

}  // namespace

// ---- Fine LiDAR profile ----------------------------------------------------------------------

TEST_CASE("FineLidarProfile with 8 sectors is the simulator's lidar_sectors, bit for bit, and finer counts pool the same rays",
          "[obs][guided_blocks]") {
  // maze_05 after a few random steps: every count against the simulator's own pooling of that
  // count (lidar.num_sectors), 8 included.
  for (const int count : {8, 16, 24, 32, 7, 500}) {
    SimConfig sim;
    sim.lidar.num_sectors = count;
    const WorldModel model(LoadScenario("maze_05"), sim);
    WorldState s = model.MakeState();
    model.Reset(3, 1, &s);
    Rng rng(5);
    Eigen::MatrixX3d actions(model.num_agents(), 3);
    for (int t = 0; t < 12; ++t) {
      for (int i = 0; i < actions.size(); ++i) actions(i) = rng.Uniform(-1.0, 1.0);
      model.Step(actions, &s);
    }
    std::vector<float> out(FineLidarWidth(count));
    for (int i = 0; i < model.num_agents(); ++i) {
      FineLidarProfile(s.lidar_ranges.row(i).data(), sim.lidar.num_rays, sim.lidar.range, count, out.data());
      for (int k = 0; k < count; ++k) {
        INFO("count " << count << " agent " << i << " sector " << k);
        CHECK(out[k] == s.lidar_sectors(i, k));
      }
    }
  }
}

TEST_CASE("FineLidarProfile: hand-computed sectors of a 10-ray scan", "[obs][guided_blocks]") {
  // 10 rays, 4 sectors of 90 degrees: sector k starts at ray ceil(10 k / 4) = 0, 3, 5, 8
  // (rays 0-2 at 0, 36, 72 degrees; 3-4 at 108, 144; 5-7 at 180, 216, 252; 8-9 at 288, 324).
  const float ranges[10] = {4.0f, 8.0f, 10.0f, 12.0f, 15.0f, 3.0f, 6.0f, 0.0f, 9.0f, 12.0f};
  float out[4];
  FineLidarProfile(ranges, 10, 10.0, 4, out);
  CHECK(out[0] == Approx(0.4));  // min(4, 8, 10) / 10
  CHECK(out[1] == 1.0f);         // min(10, 12, 15) / 10, clipped: no return within the range
  CHECK(out[2] == 0.0f);         // min(3, 6, 0) / 10
  CHECK(out[3] == Approx(0.9));  // min(9, 12) / 10
  // One sector: the nearest return of the whole scan; one per ray: each ray.
  FineLidarProfile(ranges, 10, 10.0, 1, out);
  CHECK(out[0] == 0.0f);
  float each[10];
  FineLidarProfile(ranges, 10, 10.0, 10, each);
  for (int i = 0; i < 10; ++i) CHECK(each[i] == Approx(std::min(1.0, ranges[i] / 10.0)));
}

TEST_CASE("FineLidarProfile refuses a sector count outside 1..num_rays, naming both", "[obs][guided_blocks]") {
  const std::vector<float> ranges(500, 12.0f);
  std::vector<float> out(501);
  CHECK_THROWS_AS(FineLidarProfile(ranges.data(), 500, 12.0, 501, out.data()), Error);
  CHECK_THROWS_WITH(FineLidarProfile(ranges.data(), 500, 12.0, 501, out.data()),
                    Catch::Contains("num_sectors 501") && Catch::Contains("num_rays = 500"));
  CHECK_THROWS_WITH(CheckFineLidarSectors(0, 500), Catch::Contains("num_sectors 0") && Catch::Contains("500"));
  CHECK_THROWS_WITH(CheckFineLidarSectors(-3, 500), Catch::Contains("num_sectors -3"));
  CHECK_THROWS_WITH(CheckFineLidarSectors(8, 0), Catch::Contains("num_rays must be >= 1, got 0"));
  CHECK_THROWS_WITH(FineLidarProfile(ranges.data(), 500, 0.0, 8, out.data()), Catch::Contains("range must be > 0"));
  CHECK_NOTHROW(CheckFineLidarSectors(500, 500));
  CHECK_NOTHROW(CheckFineLidarSectors(kDefaultFineSectors, LidarConfig{}.num_rays));
}

TEST_CASE("The door scene of the measurement is where the ray targets say", "[obs][guided_blocks]") {
  // The oracle of ScanDoor: rays through the door's middle see the range, rays on the wall's face
  // read 2 / cos(delta) (its near face is 2 m ahead), at a few offsets and headings.
  for (const double offset : {-0.3, 0.0, 0.25}) {
    for (const double heading : {0.0, 0.4, 2.5, 5.9}) {
      const DoorScene s = ScanDoor(offset, heading);
      const std::vector<char> targets = RayTargets(offset, heading, 500, 7.0);
      int door = 0, wall = 0;
      for (int i = 0; i < 500; ++i) {
        const double delta = std::remainder(2 * kPiRad * i / 500 - heading, 2 * kPiRad);
        const double lateral = 2.0 * std::tan(delta) - offset;
        INFO("offset " << offset << " heading " << heading << " ray " << i);
        if (targets[i] == 1 && std::abs(lateral) < 0.6) {  // clear of the jambs
          CHECK(s.ranges[i] == 12.0f);
          ++door;
        } else if (targets[i] == 2) {
          CHECK(s.ranges[i] == Approx(2.0 / std::cos(delta)).margin(1e-4));
          ++wall;
        }
      }
      CHECK(door > 20);   // about 32 degrees of 0.72
      CHECK(wall > 100);  // out to 73 degrees on either side
    }
  }
}

TEST_CASE("The door measurement: the default fine sectors read a 1.4 m door 2 m ahead open, 8 sectors never do",
          "[obs][guided_blocks]") {
  // Every offset of the door's middle in [-0.3, 0.3] m and every heading (ScanDoor, Judge).
  const int scenes = static_cast<int>(DoorOffsets().size()) * 360;
  const DoorTally chosen = MeasureDoor(kDefaultFineSectors);
  CHECK(chosen.scenes == scenes);
  CHECK(chosen.open == scenes);
  // 8 min-pooled sectors (S4) always show the frame: a 45-degree sector never fits in the
  // door's 37-39 degrees.
  const DoorTally eight = MeasureDoor(8);
  CHECK(eight.door_open == 0);
  // The counts below the default among 8, 16, 24, 32 miss the door at some headings.
  for (const int count : {8, 16, 24, 32}) {
    if (count >= kDefaultFineSectors) break;
    INFO("count " << count);
    CHECK(MeasureDoor(count).open < scenes);
  }
  // Min pooling never makes a wall read open; the halfway threshold is not a knife edge.
  CHECK(chosen.wall_open == 0);
  CHECK(MeasureDoor(kDefaultFineSectors, 0.1).open == scenes);
  CHECK(MeasureDoor(kDefaultFineSectors, 0.9).open == scenes);
}

TEST_CASE("The door measurement's table", "[.][obs][guided_blocks][measure]") {
  // Hidden (run with coopnav_test_obs "[measure]"): the table of the report.
  std::cout << "count  scenes  reads_open  door_sector_open  wall_sector_open  open@0.1  open@0.9\n";
  for (const int count : {8, 16, 20, 24, 25, 32, 0}) {
    const DoorTally t = MeasureDoor(count);
    std::cout << std::setw(5) << (count == 0 ? std::string("P8") : std::to_string(count)) << std::setw(8) << t.scenes
              << std::setw(12) << t.open << std::setw(18) << t.door_open << std::setw(18) << t.wall_open
              << std::setw(10) << MeasureDoor(count, 0.1).open << std::setw(10) << MeasureDoor(count, 0.9).open << "\n";
  }
}

// ---- Nearest teammates -----------------------------------------------------------------------

TEST_CASE("NearestTeammates: hand-computed entries, nearest first, ties by index, padding at the end", "[obs][guided_blocks]") {
  // Agent 1 at (5, 5, 1.8), velocity (1, 0, 0); scales 12 m and (4, 4, 2) m/s.
  const std::vector<Eigen::Vector3d> p = {{8.0, 5.0, 1.8},    // 0: 3 m east
                                          {5.0, 5.0, 1.8},    // 1: self
                                          {5.0, 9.0, 1.8},    // 2: 4 m north
                                          {2.0, 5.0, 1.8},    // 3: 3 m west (ties with 0: after it)
                                          {5.0, 5.0, 17.9}};  // 4: 16.1 m above: beyond 12 m, absent
  const std::vector<Eigen::Vector3d> v = {{-2.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {0.0, 3.0, 1.0}, {1.0, 0.0, -0.5},
                                          {0.0, 0.0, 0.0}};
  const TeammateScales scales;  // the default SimConfig's: 12 m, 2 (2, 2, 1) m/s
  CHECK(scales.position == TeammateScalesFor(SimConfig{}).position);
  CHECK(scales.velocity == TeammateScalesFor(SimConfig{}).velocity);
  std::vector<float> out(TeammatesWidth(5), -7.0f);
  NearestTeammates(1, p, v, 5, scales, out.data());
  const float expected[5][kTeammateEntryWidth] = {
      // agent 0: (3, 0, 0) / 12 = (0.25, 0, 0); (-2 - 1, 0, 0) / 4 = (-0.75, 0, 0)
      {0.25f, 0.0f, 0.0f, -0.75f, 0.0f, 0.0f, 1.0f},
      // agent 3: (-3, 0, 0) / 12 = (-0.25, 0, 0); (0, 0, -0.5) / (4, 4, 2) = (0, 0, -0.25)
      {-0.25f, 0.0f, 0.0f, 0.0f, 0.0f, -0.25f, 1.0f},
      // agent 2: (0, 4, 0) / 12 = (0, 0.3333, 0); (-1, 3, 1) / (4, 4, 2) = (-0.25, 0.75, 0.5)
      {0.0f, 1.0f / 3.0f, 0.0f, -0.25f, 0.75f, 0.5f, 1.0f},
      // agent 4 is beyond the LiDAR range (16.1 m > 12 m), and there is no fifth teammate
      {0, 0, 0, 0, 0, 0, 0},
      {0, 0, 0, 0, 0, 0, 0}};
  for (int slot = 0; slot < 5; ++slot)
    for (int c = 0; c < kTeammateEntryWidth; ++c) {
      INFO("slot " << slot << " entry " << c);
      CHECK(out[slot * kTeammateEntryWidth + c] == Approx(expected[slot][c]).margin(1e-6));
    }
  // k = 1: the nearest only (agent 0, the lower index of the 3 m tie); k = 0: nothing written.
  std::vector<float> one(TeammatesWidth(1));
  NearestTeammates(1, p, v, 1, scales, one.data());
  CHECK(one[0] == 0.25f);
  CHECK(one[6] == 1.0f);
  float untouched = 5.0f;
  NearestTeammates(1, p, v, 0, scales, &untouched);
  CHECK(untouched == 5.0f);
  CHECK(TeammatesWidth(0) == 0);
}

TEST_CASE("NearestTeammates: a lone agent is all padding, a teammate exactly at the range is present, clipping", "[obs][guided_blocks]") {
  const TeammateScales scales;
  std::vector<float> out(TeammatesWidth(2), 9.0f);
  NearestTeammates(0, {{1.0, 1.0, 1.0}}, {{0.0, 0.0, 0.0}}, 2, scales, out.data());
  for (const float x : out) CHECK(x == 0.0f);
  // 12 m east exactly: present, dx = 1. A relative velocity of (-8, 0, 3) m/s (a push out of a
  // contact) clips to (-1, 0, 1); 12.01 m: absent.
  NearestTeammates(0, {{0.0, 0.0, 1.8}, {12.0, 0.0, 1.8}, {0.0, -12.01, 1.8}},
                   {{4.0, 0.0, -1.0}, {-4.0, 0.0, 2.0}, {0.0, 0.0, 0.0}}, 2, scales, out.data());
  const float expected[] = {1.0f, 0.0f, 0.0f, -1.0f, 0.0f, 1.0f, 1.0f, 0, 0, 0, 0, 0, 0, 0};
  for (int c = 0; c < TeammatesWidth(2); ++c) {
    INFO("entry " << c);
    CHECK(out[c] == expected[c]);
  }
  for (const float x : out) {
    CHECK(x >= kTeammatesRange.low);
    CHECK(x <= kTeammatesRange.high);
  }
}

TEST_CASE("NearestTeammates orders a random team by distance, then index, every entry in range", "[obs][guided_blocks]") {
  Rng rng(11);
  const TeammateScales scales = TeammateScalesFor(SimConfig{});
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 1 + static_cast<int>(rng.Uniform() * 9);
    std::vector<Eigen::Vector3d> p(n), v(n);
    for (int j = 0; j < n; ++j) {
      // Integer grid positions: many exact ties.
      p[j] = Eigen::Vector3d(std::floor(rng.Uniform(0.0, 20.0)), std::floor(rng.Uniform(0.0, 20.0)), 1.8);
      v[j] = Eigen::Vector3d(rng.Uniform(-2.0, 2.0), rng.Uniform(-2.0, 2.0), rng.Uniform(-1.0, 1.0));
    }
    const int self = static_cast<int>(rng.Uniform() * n), k = 4;
    std::vector<float> out(TeammatesWidth(k));
    NearestTeammates(self, p, v, k, scales, out.data());
    // The oracle: sort the others by (distance, index), drop those beyond 12 m.
    std::vector<std::pair<double, int>> order;
    for (int j = 0; j < n; ++j)
      if (j != self && (p[j] - p[self]).norm() <= 12.0) order.emplace_back((p[j] - p[self]).norm(), j);
    std::sort(order.begin(), order.end());
    for (int slot = 0; slot < k; ++slot) {
      const float* e = out.data() + slot * kTeammateEntryWidth;
      INFO("trial " << trial << " slot " << slot);
      if (slot < static_cast<int>(order.size())) {
        const Eigen::Vector3d d = (p[order[slot].second] - p[self]) / 12.0;
        CHECK(e[6] == 1.0f);
        for (int c = 0; c < 3; ++c) CHECK(e[c] == Approx(d[c]).margin(1e-6));
      } else {
        for (int c = 0; c < kTeammateEntryWidth; ++c) CHECK(e[c] == 0.0f);
      }
      for (int c = 0; c < kTeammateEntryWidth; ++c) {
        CHECK(e[c] >= -1.0f);
        CHECK(e[c] <= 1.0f);
      }
    }
  }
}

TEST_CASE("NearestTeammates refuses mismatched sizes, a bad agent index, k < 0 and non-positive scales", "[obs][guided_blocks]") {
  const std::vector<Eigen::Vector3d> p(3, Eigen::Vector3d::Zero()), v2(2, Eigen::Vector3d::Zero());
  std::vector<float> out(TeammatesWidth(2));
  const TeammateScales scales;
  CHECK_THROWS_WITH(NearestTeammates(0, p, v2, 2, scales, out.data()), Catch::Contains("3 positions but 2 velocities"));
  CHECK_THROWS_WITH(NearestTeammates(3, p, p, 2, scales, out.data()), Catch::Contains("agent 3 outside [0, 3)"));
  CHECK_THROWS_WITH(NearestTeammates(-1, p, p, 2, scales, out.data()), Catch::Contains("agent -1"));
  CHECK_THROWS_WITH(NearestTeammates(0, p, p, -1, scales, out.data()), Catch::Contains("k must be >= 0, got -1"));
  TeammateScales bad;
  bad.velocity.z() = 0.0;
  CHECK_THROWS_AS(NearestTeammates(0, p, p, 2, bad, out.data()), Error);
  bad = TeammateScales{};
  bad.position = -1.0;
  CHECK_THROWS_WITH(NearestTeammates(0, p, p, 2, bad, out.data()), Catch::Contains("position -1"));
}

// ---- Path guide ------------------------------------------------------------------------------

TEST_CASE("EncodePathGuide: hand-computed entries with a path, clipped, and the straight-line reading without", "[obs][guided_blocks]") {
  float out[kPathGuideWidth];
  GuideReading r;
  r.lookahead_offset = {1.0, -1.5};  // / 2 m -> (0.5, -0.75)
  r.remaining_length = 14.0;         // / (2 * 28 m) -> 0.25
  r.has_path = true;
  EncodePathGuide(r, 2.0, 28.0, out);
  CHECK(out[0] == Approx(0.5));
  CHECK(out[1] == Approx(-0.75));
  CHECK(out[2] == Approx(0.25));
  CHECK(out[3] == 1.0f);
  // A look-ahead point just past the look-ahead (the goal itself, a cell's centre) and a path
  // longer than 2 d_max clip: (2.3, 0) / 2 -> 1; 70 / 56 -> 1.
  r.lookahead_offset = {2.3, 0.0};
  r.remaining_length = 70.0;
  EncodePathGuide(r, 2.0, 28.0, out);
  CHECK(out[0] == 1.0f);
  CHECK(out[2] == 1.0f);
  // No path, goal (6, 8) m away: distance 10, bearing (0.6, 0.8); offset = the bearing times the
  // 2 m look-ahead = (1.2, 1.6), encoded (0.6, 0.8); remaining 10 / 56 = 0.17857; flag 0.
  const GuideReading far = StraightLineGuide({6.0, 8.0}, 2.0);
  CHECK(far.lookahead_offset.x() == Approx(1.2));
  CHECK(far.lookahead_offset.y() == Approx(1.6));
  CHECK(far.remaining_length == Approx(10.0));
  CHECK_FALSE(far.has_path);
  EncodePathGuide(far, 2.0, 28.0, out);
  CHECK(out[0] == Approx(0.6));
  CHECK(out[1] == Approx(0.8));
  CHECK(out[2] == Approx(10.0 / 56.0));
  CHECK(out[3] == 0.0f);
  // Goal (0.3, -0.4) m away, nearer than the look-ahead: the offset is the goal vector itself,
  // encoded (0.15, -0.2) = the bearing (0.6, -0.8) times 0.5 m / 2 m; remaining 0.5 / 56.
  const GuideReading near = StraightLineGuide({0.3, -0.4}, 2.0);
  EncodePathGuide(near, 2.0, 28.0, out);
  CHECK(out[0] == Approx(0.15));
  CHECK(out[1] == Approx(-0.2));
  CHECK(out[2] == Approx(0.5 / 56.0));
  CHECK(out[3] == 0.0f);
  // At the goal: all zero.
  EncodePathGuide(StraightLineGuide({0.0, 0.0}, 2.0), 2.0, 28.0, out);
  for (const float x : out) CHECK(x == 0.0f);
  for (const float x : out) {
    CHECK(x >= kPathGuideRange.low);
    CHECK(x <= kPathGuideRange.high);
  }
}

TEST_CASE("EncodePathGuide and StraightLineGuide refuse a non-positive look-ahead or d_max", "[obs][guided_blocks]") {
  float out[kPathGuideWidth];
  CHECK_THROWS_WITH(EncodePathGuide(GuideReading{}, 0.0, 28.0, out), Catch::Contains("look-ahead must be > 0 m, got 0"));
  CHECK_THROWS_WITH(EncodePathGuide(GuideReading{}, 2.0, -1.0, out), Catch::Contains("d_max must be > 0 m, got -1"));
  CHECK_THROWS_WITH(StraightLineGuide({3.0, 4.0}, -2.0), Catch::Contains("look-ahead must be > 0 m, got -2"));
}
