// The guided observation's blocks (ours, beyond S6; opt-in, the paper's 33 entries stay the
// default): pure encoders of what the 33 entries leave out, each writing one block of floats.
//   fine LiDAR   num_sectors  min range per sector / R, the sectors of S4 made finer   [0, 1]
//   teammates    7 k          the k nearest teammates: position, velocity, presence     [-1, 1]
//   path guide   4            the sensed-map path's look-ahead, remaining length, flag  [-1, 1]
// Every vector is in the world frame, as the goal vector and velocity of S6 are; the layout
// describes a block by (name, width, range), read from the constants and functions here.
// docs/spec.md S4 and S6; the path guide's reading comes from task/path_guide.hpp.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "coopnav/env/config.hpp"

namespace coopnav {

// Every entry of a block lies in [low, high].
struct BlockRange {
  float low;
  float high;
};

// ---- Fine LiDAR profile ----------------------------------------------------------------------
// The horizontal scan min-pooled into num_sectors equal sectors exactly as the simulator pools
// its 8 (RayCaster::Sectors): sector k holds the rays i with 2 pi i / num_rays in
// [2 pi k / num_sectors, 2 pi (k + 1) / num_sectors), i.e. from ceil(k num_rays / num_sectors),
// sector 0 starting at +x, counter-clockwise, world frame; reading = min(range, min ray) / range.
// With 500 rays and 24 sectors a sector holds 20 or 21 rays (500 / 24 is not whole), as the 8
// of S4 hold 62 or 63.

// The default count: the fewest of 8, 16, 24, 32 sectors that read a 1.4 m door 2 m ahead open
// at every lateral offset within +-0.3 m and every heading tried (4680 scenes; 8 sectors: none,
// 16: 2772, 24: all; test/obs/guided_blocks_test.cpp, "The door measurement"). Seen past both
// faces of its 0.2 m jambs the door spans 34.7-35.3 degrees there: a sector fits in it at every
// alignment only if narrower than half that (24 sectors: 15 degrees; 20: 18, 4640 scenes of 4680).
inline constexpr int kDefaultFineSectors = 24;
inline constexpr BlockRange kFineLidarRange{0.0f, 1.0f};
inline constexpr int FineLidarWidth(int num_sectors) { return num_sectors; }

// Throws coopnav::Error unless 1 <= num_sectors <= num_rays (each sector needs a ray).
void CheckFineLidarSectors(int num_sectors, int num_rays);

// `ranges`: (num_rays) metres, the simulator's ray i at 2 pi i / num_rays; `out`: (num_sectors).
// Throws for num_sectors out of range or lidar_range <= 0.
void FineLidarProfile(const float* ranges, int num_rays, double lidar_range, int num_sectors, float* out);

// ---- Nearest teammates -----------------------------------------------------------------------
// For agent `self`, the k nearest other agents (3D distance), nearest first, ties by the lower
// agent index; each entry (teammate - self) / position scale, (teammate velocity - self
// velocity) / velocity scale (per axis), both clipped to [-1, 1], and presence 1. A teammate
// farther than the position scale (the LiDAR range: beyond it the UAV could not see it either)
// is absent; slots without a teammate (a team smaller than k + 1, absent ones) are all 0.
// Arrived teammates count: they hover at their goals, still bodies to fly round.
inline constexpr int kTeammateEntryWidth = 7;  // dx, dy, dz, dvx, dvy, dvz, present
inline constexpr int TeammatesWidth(int k) { return k * kTeammateEntryWidth; }
inline constexpr BlockRange kTeammatesRange{-1.0f, 1.0f};  // presence in [0, 1]

struct TeammateScales {
  double position = 12.0;                                     // m, the LiDAR range
  Eigen::Vector3d velocity = Eigen::Vector3d(4.0, 4.0, 2.0);  // m/s, 2 (v_max_xy, v_max_xy, v_max_z)
};
// The LiDAR range and twice the speed limits of `sim` (the largest closing speed).
TeammateScales TeammateScalesFor(const SimConfig& sim);

// `positions`, `velocities`: (N) metres and m/s; `out`: (TeammatesWidth(k)). Throws for sizes
// that differ, `self` outside [0, N), k < 0 or scales <= 0. Allocates nothing.
void NearestTeammates(int self, const std::vector<Eigen::Vector3d>& positions,
                      const std::vector<Eigen::Vector3d>& velocities, int k, const TeammateScales& scales,
                      float* out);

// ---- Path guide ------------------------------------------------------------------------------
// What the path on the UAV's own sensed map says (task/path_guide.hpp fills it).
struct GuideReading {
  Eigen::Vector2d lookahead_offset = Eigen::Vector2d::Zero();  // m, look-ahead point - position (x, y)
  double remaining_length = 0.0;                               // m, along the path to the goal
  bool has_path = false;
};

// The reading without a path: the goal's bearing, as far as the look-ahead reaches
// (to_goal * min(1, lookahead / |to_goal|)), and the straight horizontal distance. `to_goal`:
// goal - position (x, y), m.
GuideReading StraightLineGuide(const Eigen::Vector2d& to_goal, double lookahead);

// (dx, dy) / lookahead clipped to [-1, 1], remaining / (2 d_max) clipped to [0, 1], has_path
// 0/1 into `out` (kPathGuideWidth). Without a path (StraightLineGuide) the first two are the goal's
// unit bearing times min(1, goal distance / lookahead). Throws for lookahead or d_max <= 0.
inline constexpr int kPathGuideWidth = 4;
inline constexpr BlockRange kPathGuideRange{-1.0f, 1.0f};  // entries 2 and 3 in [0, 1]
void EncodePathGuide(const GuideReading& reading, double lookahead, double d_max, float* out);

}  // namespace coopnav
