#include "coopnav/obs/guided_blocks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "coopnav/core/error.hpp"

namespace coopnav {
namespace {

float Clip(double x, double lo, double hi) { return static_cast<float>(std::clamp(x, lo, hi)); }

}  // namespace

void CheckFineLidarSectors(int num_sectors, int num_rays) {
  COOPNAV_THROW_UNLESS(num_rays >= 1, "fine LiDAR profile: num_rays must be >= 1, got " << num_rays);
  COOPNAV_THROW_UNLESS(num_sectors >= 1 && num_sectors <= num_rays,
                       "fine LiDAR profile: num_sectors " << num_sectors << " must lie in [1, num_rays = " << num_rays
                                                          << "] (each sector needs at least one ray)");
}

void FineLidarProfile(const float* ranges, int num_rays, double lidar_range, int num_sectors, float* out) {
  CheckFineLidarSectors(num_sectors, num_rays);
  COOPNAV_THROW_UNLESS(lidar_range > 0.0, "fine LiDAR profile: the LiDAR range must be > 0 m, got " << lidar_range);
  // The arithmetic of RayCaster::Sectors (src/env/lidar.cpp), so that num_sectors = 8 gives the
  // simulator's readings bit for bit (the test checks it).
  const float range = static_cast<float>(lidar_range);
  const float inv = static_cast<float>(1.0 / lidar_range);
  const long long n = num_rays, s = num_sectors;
  int begin = 0;
  for (long long k = 0; k < s; ++k) {
    const int end = static_cast<int>(((k + 1) * n + s - 1) / s);  // first ray at or past 2 pi (k + 1) / s
    float m = range;
    for (int i = begin; i < end; ++i) m = std::min(m, ranges[i]);
    out[k] = std::clamp(m * inv, 0.0f, 1.0f);
    begin = end;
  }
}

TeammateScales TeammateScalesFor(const SimConfig& sim) {
  TeammateScales s;
  s.position = sim.lidar.range;
  s.velocity = 2.0 * Eigen::Vector3d(sim.uav.v_max_xy, sim.uav.v_max_xy, sim.uav.v_max_z);
  return s;
}

void NearestTeammates(int self, const std::vector<Eigen::Vector3d>& positions,
                      const std::vector<Eigen::Vector3d>& velocities, int k, const TeammateScales& scales,
                      float* out) {
  const int n = static_cast<int>(positions.size());
  COOPNAV_THROW_UNLESS(static_cast<int>(velocities.size()) == n,
                       "nearest teammates: " << n << " positions but " << velocities.size() << " velocities");
  COOPNAV_THROW_UNLESS(self >= 0 && self < n, "nearest teammates: agent " << self << " outside [0, " << n << ")");
  COOPNAV_THROW_UNLESS(k >= 0, "nearest teammates: k must be >= 0, got " << k);
  COOPNAV_THROW_UNLESS(scales.position > 0.0 && (scales.velocity.array() > 0.0).all(),
                       "nearest teammates: scales must be > 0, got position " << scales.position << ", velocity ("
                           << scales.velocity.transpose() << ")");
  std::fill(out, out + TeammatesWidth(k), 0.0f);
  const Eigen::Vector3d& p = positions[self];
  const Eigen::Vector3d& v = velocities[self];
  // k selection passes instead of a sort: nothing to allocate, and N is a team (<= 64). Each pass
  // takes the least (distance, index) after the last one taken, so the order is total.
  double last_d = -1.0;
  int last_j = -1;
  for (int slot = 0; slot < k; ++slot) {
    double best_d = std::numeric_limits<double>::infinity();
    int best_j = -1;
    for (int j = 0; j < n; ++j) {
      if (j == self) continue;
      const double d = (positions[j] - p).norm();
      if (d > scales.position) continue;                                  // absent: beyond the LiDAR
      if (d < last_d || (d == last_d && j <= last_j)) continue;           // taken already
      if (d < best_d || (d == best_d && j < best_j)) best_d = d, best_j = j;
    }
    if (best_j < 0) break;  // the rest stay padding
    float* e = out + slot * kTeammateEntryWidth;
    const Eigen::Vector3d dp = (positions[best_j] - p) / scales.position;
    const Eigen::Vector3d dv = (velocities[best_j] - v).cwiseQuotient(scales.velocity);
    for (int c = 0; c < 3; ++c) {
      e[c] = Clip(dp[c], -1.0, 1.0);
      e[3 + c] = Clip(dv[c], -1.0, 1.0);
    }
    e[6] = 1.0f;
    last_d = best_d;
    last_j = best_j;
  }
}

GuideReading StraightLineGuide(const Eigen::Vector2d& to_goal, double lookahead) {
  COOPNAV_THROW_UNLESS(lookahead > 0.0, "path guide: the look-ahead must be > 0 m, got " << lookahead);
  GuideReading r;
  const double d = to_goal.norm();
  r.lookahead_offset = d > lookahead ? Eigen::Vector2d(to_goal * (lookahead / d)) : to_goal;
  r.remaining_length = d;
  r.has_path = false;
  return r;
}

void EncodePathGuide(const GuideReading& reading, double lookahead, double d_max, float* out) {
  COOPNAV_THROW_UNLESS(lookahead > 0.0, "path guide: the look-ahead must be > 0 m, got " << lookahead);
  COOPNAV_THROW_UNLESS(d_max > 0.0, "path guide: d_max must be > 0 m, got " << d_max);
  out[0] = Clip(reading.lookahead_offset.x() / lookahead, -1.0, 1.0);
  out[1] = Clip(reading.lookahead_offset.y() / lookahead, -1.0, 1.0);
  // 2 d_max: a path round the maze is longer than the diagonal, rarely twice it.
  out[2] = Clip(reading.remaining_length / (2.0 * d_max), 0.0, 1.0);
  out[3] = reading.has_path ? 1.0f : 0.0f;
}

}  // namespace coopnav
