#include "coopnav/env/lidar.hpp"

#include <cmath>

#include "coopnav/core/error.hpp"
#include "env/geometry2d.hpp"

namespace coopnav {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;

inline double WrapPi(double a) {
  while (a > kPi) a -= kTwoPi;
  while (a <= -kPi) a += kTwoPi;
  return a;
}

// Slab test of a ray (origin o, direction d) against an axis-aligned box [lo, hi] in `dims`
// dimensions; returns the entry distance (0 if the origin is inside) or +inf.
template <int Dims>
double SlabEntry(const double* o, const double* d, const double* lo, const double* hi) {
  double t_in = 0.0, t_out = std::numeric_limits<double>::infinity();
  for (int k = 0; k < Dims; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (o[k] < lo[k] || o[k] > hi[k]) return std::numeric_limits<double>::infinity();
      continue;
    }
    double t1 = (lo[k] - o[k]) / d[k], t2 = (hi[k] - o[k]) / d[k];
    if (t1 > t2) std::swap(t1, t2);
    t_in = std::max(t_in, t1);
    t_out = std::min(t_out, t2);
    if (t_in > t_out) return std::numeric_limits<double>::infinity();
  }
  return t_in;
}

}  // namespace

RayCaster::RayCaster(const Scenario& scenario, const LidarConfig& config) : config_(config) {
  COOPNAV_THROW_UNLESS(config.num_rays >= 1 && config.num_rays <= 100000, "lidar.num_rays: expected 1..100000, got " << config.num_rays);
  COOPNAV_THROW_UNLESS(config.num_sectors >= 1 && config.num_sectors <= config.num_rays,
                       "lidar.num_sectors: expected 1..num_rays, got " << config.num_sectors);
  COOPNAV_THROW_UNLESS(config.range > 0, "lidar.range: expected a positive range, got " << config.range);
  auto add_rect = [&](const BoxObstacle& b) {
    const detail::Rect2 r = detail::RectOf(b);
    rects_.push_back(Rect{r.center, r.half, r.c, r.s, r.z_lo, r.z_hi});
  };
  for (const auto& b : scenario.boxes) add_rect(b);
  for (const auto& b : detail::BoundaryWalls(scenario)) add_rect(b);
  for (const auto& c : scenario.cylinders) {
    const detail::Circle2 circle = detail::CircleOf(c, scenario);
    circles_.push_back(Circle{circle.center, circle.radius, circle.z_lo, circle.z_hi});
  }
  for (const auto& m : scenario.moving) moving_sizes_.push_back(m.size);
  const int n = config.num_rays;
  cos_.resize(n);
  sin_.resize(n);
  for (int i = 0; i < n; ++i) {
    const double a = kTwoPi * i / n;
    cos_[i] = std::cos(a);
    sin_[i] = std::sin(a);
  }
  sector_begin_.resize(config.num_sectors + 1);
  for (int k = 0; k <= config.num_sectors; ++k) {
    // First ray whose angle 2*pi*i/n is >= 2*pi*k/S, i.e. i >= k*n/S.
    sector_begin_[k] = static_cast<int>((static_cast<long long>(k) * n + config.num_sectors - 1) / config.num_sectors);
  }
}

int RayCaster::SectorBegin(int k) const { return sector_begin_[k]; }

void RayCaster::CastRect(const Eigen::Vector2d& o, const Rect& r, float* ranges) const {
  const double range = config_.range;
  const Eigen::Vector2d d = r.center - o;
  const double bound = r.half.norm();
  if (d.norm() - bound >= range) return;  // cull: entirely out of range
  // Origin in the rectangle's frame.
  const double ox = r.c * (-d.x()) + r.s * (-d.y());
  const double oy = -r.s * (-d.x()) + r.c * (-d.y());
  const int n = config_.num_rays;
  if (std::abs(ox) <= r.half.x() && std::abs(oy) <= r.half.y()) {
    for (int i = 0; i < n; ++i) ranges[i] = 0.0f;  // sensor inside the obstacle
    return;
  }
  // Angular interval subtended by the four corners, relative to the direction of the centre.
  const double a0 = std::atan2(d.y(), d.x());
  double lo = 0.0, hi = 0.0;
  for (int k = 0; k < 4; ++k) {
    const double lx = (k & 1 ? 1 : -1) * r.half.x(), ly = (k & 2 ? 1 : -1) * r.half.y();
    const double wx = r.center.x() + r.c * lx - r.s * ly - o.x();
    const double wy = r.center.y() + r.s * lx + r.c * ly - o.y();
    const double delta = WrapPi(std::atan2(wy, wx) - a0);
    lo = std::min(lo, delta);
    hi = std::max(hi, delta);
  }
  const double step = kTwoPi / n;
  const long k_lo = static_cast<long>(std::ceil((a0 + lo) / step - 1e-9));
  const long k_hi = static_cast<long>(std::floor((a0 + hi) / step + 1e-9));
  const double o_local[2] = {ox, oy};
  const double box_lo[2] = {-r.half.x(), -r.half.y()}, box_hi[2] = {r.half.x(), r.half.y()};
  for (long k = k_lo; k <= k_hi; ++k) {
    const int i = static_cast<int>(((k % n) + n) % n);
    const double dir[2] = {r.c * cos_[i] + r.s * sin_[i], -r.s * cos_[i] + r.c * sin_[i]};
    const double t = SlabEntry<2>(o_local, dir, box_lo, box_hi);
    if (t < ranges[i]) ranges[i] = static_cast<float>(t);
  }
}

void RayCaster::CastCircle(const Eigen::Vector2d& o, const Eigen::Vector2d& c, double radius, float* ranges) const {
  const Eigen::Vector2d d = c - o;
  const double dist = d.norm();
  const int n = config_.num_rays;
  if (dist - radius >= config_.range) return;
  if (dist <= radius) {
    for (int i = 0; i < n; ++i) ranges[i] = 0.0f;
    return;
  }
  const double a0 = std::atan2(d.y(), d.x());
  const double half_width = std::asin(radius / dist);
  const double step = kTwoPi / n;
  const long k_lo = static_cast<long>(std::ceil((a0 - half_width) / step - 1e-9));
  const long k_hi = static_cast<long>(std::floor((a0 + half_width) / step + 1e-9));
  const double c2 = dist * dist - radius * radius;
  for (long k = k_lo; k <= k_hi; ++k) {
    const int i = static_cast<int>(((k % n) + n) % n);
    const double b = d.x() * cos_[i] + d.y() * sin_[i];
    const double disc = b * b - c2;
    if (disc < 0 || b <= 0) continue;
    const double t = b - std::sqrt(disc);
    if (t < ranges[i]) ranges[i] = static_cast<float>(t);
  }
}

void RayCaster::CastRays(const Eigen::Vector3d& sensor, int self, const DynamicScene& scene, float* ranges) const {
  const int n = config_.num_rays;
  const float range = static_cast<float>(config_.range);
  for (int i = 0; i < n; ++i) ranges[i] = range;
  const Eigen::Vector2d o = sensor.head<2>();
  const double z = sensor.z();
  for (const Rect& r : rects_)
    if (z >= r.z_lo && z <= r.z_hi) CastRect(o, r, ranges);
  for (const Circle& c : circles_)
    if (z >= c.z_lo && z <= c.z_hi) CastCircle(o, c.center, c.radius, ranges);
  if (scene.moving_centers) {
    const auto& centers = *scene.moving_centers;
    for (std::size_t m = 0; m < centers.size(); ++m) {
      const Eigen::Vector3d& size = moving_sizes_[m];
      const double z_lo = centers[m].z() - 0.5 * size.z(), z_hi = centers[m].z() + 0.5 * size.z();
      if (z < z_lo || z > z_hi) continue;
      CastRect(o, Rect{centers[m].head<2>(), 0.5 * size.head<2>(), 1.0, 0.0, z_lo, z_hi}, ranges);
    }
  }
  if (scene.agent_positions) {
    const auto& agents = *scene.agent_positions;
    const double r = scene.agent_radius;
    for (std::size_t j = 0; j < agents.size(); ++j) {
      if (static_cast<int>(j) == self) continue;
      const double dz = z - agents[j].z();
      if (std::abs(dz) >= r) continue;
      CastCircle(o, agents[j].head<2>(), std::sqrt(r * r - dz * dz), ranges);
    }
  }
}

double RayCaster::CastRayBruteForce(const Eigen::Vector3d& sensor, double angle, int self, const DynamicScene& scene) const {
  const Eigen::Vector3d dir(std::cos(angle), std::sin(angle), 0.0);
  double best = config_.range;
  // Oriented 3D box: transform the ray into the box frame and run the 3D slab test.
  auto box = [&](const Eigen::Vector3d& center, const Eigen::Vector3d& half, double c, double s) {
    const Eigen::Matrix3d rot = (Eigen::Matrix3d() << c, -s, 0, s, c, 0, 0, 0, 1).finished();
    const Eigen::Vector3d o = rot.transpose() * (sensor - center);
    const Eigen::Vector3d d = rot.transpose() * dir;
    const Eigen::Vector3d lo = -half, hi = half;
    best = std::min(best, SlabEntry<3>(o.data(), d.data(), lo.data(), hi.data()));
  };
  for (const Rect& r : rects_) {
    box(Eigen::Vector3d(r.center.x(), r.center.y(), 0.5 * (r.z_lo + r.z_hi)),
        Eigen::Vector3d(r.half.x(), r.half.y(), 0.5 * (r.z_hi - r.z_lo)), r.c, r.s);
  }
  for (const Circle& cyl : circles_) {
    // Vertical cylinder: quadratic in the horizontal plane, then the height check at the hit.
    const Eigen::Vector2d o = sensor.head<2>() - cyl.center, d = dir.head<2>();
    const double a = d.squaredNorm(), b = o.dot(d), c = o.squaredNorm() - cyl.radius * cyl.radius;
    if (c <= 0) {
      if (sensor.z() >= cyl.z_lo && sensor.z() <= cyl.z_hi) best = 0;
      continue;
    }
    const double disc = b * b - a * c;
    if (disc < 0) continue;
    const double t = (-b - std::sqrt(disc)) / a;
    const double zt = sensor.z() + t * dir.z();
    if (t >= 0 && zt >= cyl.z_lo && zt <= cyl.z_hi) best = std::min(best, t);
  }
  if (scene.moving_centers) {
    for (std::size_t m = 0; m < scene.moving_centers->size(); ++m) {
      box((*scene.moving_centers)[m], 0.5 * moving_sizes_[m], 1.0, 0.0);
    }
  }
  if (scene.agent_positions) {
    for (std::size_t j = 0; j < scene.agent_positions->size(); ++j) {
      if (static_cast<int>(j) == self) continue;
      const Eigen::Vector3d o = sensor - (*scene.agent_positions)[j];
      const double r = scene.agent_radius;
      const double b = o.dot(dir), c = o.squaredNorm() - r * r;
      if (c <= 0) {
        best = 0;
        continue;
      }
      const double disc = b * b - c;
      if (disc < 0) continue;
      const double t = -b - std::sqrt(disc);
      if (t >= 0) best = std::min(best, t);
    }
  }
  return best;
}

void RayCaster::Sectors(const float* ranges, float* sectors) const {
  const float inv = static_cast<float>(1.0 / config_.range);
  for (int k = 0; k < config_.num_sectors; ++k) {
    float m = static_cast<float>(config_.range);
    for (int i = sector_begin_[k]; i < sector_begin_[k + 1]; ++i) m = std::min(m, ranges[i]);
    sectors[k] = std::clamp(m * inv, 0.0f, 1.0f);
  }
}

}  // namespace coopnav
