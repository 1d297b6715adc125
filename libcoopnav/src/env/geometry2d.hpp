// Horizontal cross-sections of the static scene: boxes become oriented rectangles and cylinders
// circles, each with the z range over which it exists. Shared by the occupancy grid (A*) and the
// LiDAR's fast path, so both see the same scene.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "coopnav/env/scenario.hpp"

namespace coopnav::detail {

struct Rect2 {
  Eigen::Vector2d center, half;  // metres
  double c = 1, s = 0;           // cos/sin of yaw
  double z_lo = 0, z_hi = 0;     // vertical extent, metres
};

struct Circle2 {
  Eigen::Vector2d center;
  double radius = 0, z_lo = 0, z_hi = 0;
};

// Signed distance from p to an oriented rectangle (negative inside).
inline double SignedDistance(const Rect2& r, const Eigen::Vector2d& p) {
  const Eigen::Vector2d d = p - r.center;
  const Eigen::Vector2d local(r.c * d.x() + r.s * d.y(), -r.s * d.x() + r.c * d.y());
  const Eigen::Vector2d q = local.cwiseAbs() - r.half;
  const double outside = q.cwiseMax(0.0).norm();
  const double inside = std::min(std::max(q.x(), q.y()), 0.0);
  return outside + inside;
}

inline double SignedDistance(const Circle2& c, const Eigen::Vector2d& p) { return (p - c.center).norm() - c.radius; }

inline Rect2 RectOf(const BoxObstacle& b) {
  Rect2 r;
  r.center = b.center.head<2>();
  r.half = 0.5 * b.size.head<2>();
  r.c = std::cos(b.yaw);
  r.s = std::sin(b.yaw);
  r.z_lo = b.center.z() - 0.5 * b.size.z();
  r.z_hi = b.center.z() + 0.5 * b.size.z();
  return r;
}

inline Circle2 CircleOf(const CylinderObstacle& c, const Scenario& s) {
  const double top = c.height > 0 ? s.bounds_min.z() + c.height : s.bounds_max.z();
  return Circle2{c.center, c.radius, s.bounds_min.z(), top};
}

// The static scene at altitude z: the rectangles and circles that exist there, with the bounds.
// Built once for many queries (the validation asks it for every start and goal, the occupancy
// grid for every cell near an obstacle).
struct CrossSection {
  std::vector<Rect2> rects;
  std::vector<Circle2> circles;
  Eigen::Vector2d lo, hi;  // the bounds' corners

  CrossSection(const Scenario& s, double z) : lo(s.bounds_min.head<2>()), hi(s.bounds_max.head<2>()) {
    for (const auto& b : s.boxes) {
      const Rect2 r = RectOf(b);
      if (z >= r.z_lo && z <= r.z_hi) rects.push_back(r);
    }
    for (const auto& c : s.cylinders) {
      const Circle2 circle = CircleOf(c, s);
      if (z >= circle.z_lo && z <= circle.z_hi) circles.push_back(circle);
    }
  }
  // Distance to the inside faces of the bounds.
  double BoundaryDistance(const Eigen::Vector2d& p) const {
    return std::min({p.x() - lo.x(), hi.x() - p.x(), p.y() - lo.y(), hi.y() - p.y()});
  }
  // Signed distance to the nearest obstacle or boundary face (StaticDistance2D).
  double Distance(const Eigen::Vector2d& p) const {
    double d = BoundaryDistance(p);
    for (const Rect2& r : rects) d = std::min(d, SignedDistance(r, p));
    for (const Circle2& c : circles) d = std::min(d, SignedDistance(c, p));
    return d;
  }
};

// The four implicit boundary walls (S1), `thickness` metres thick just outside the bounds.
inline std::vector<BoxObstacle> BoundaryWalls(const Scenario& s, double thickness = 1.0) {
  const Eigen::Vector3d lo = s.bounds_min, hi = s.bounds_max, mid = 0.5 * (lo + hi), ext = hi - lo;
  const double t = thickness;
  std::vector<BoxObstacle> walls(4);
  walls[0].center = {lo.x() - 0.5 * t, mid.y(), mid.z()};
  walls[0].size = {t, ext.y() + 2 * t, ext.z()};
  walls[1].center = {hi.x() + 0.5 * t, mid.y(), mid.z()};
  walls[1].size = {t, ext.y() + 2 * t, ext.z()};
  walls[2].center = {mid.x(), lo.y() - 0.5 * t, mid.z()};
  walls[2].size = {ext.x() + 2 * t, t, ext.z()};
  walls[3].center = {mid.x(), hi.y() + 0.5 * t, mid.z()};
  walls[3].size = {ext.x() + 2 * t, t, ext.z()};
  return walls;
}

}  // namespace coopnav::detail
