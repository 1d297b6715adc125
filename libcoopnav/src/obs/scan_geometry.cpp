#include "coopnav/obs/scan_geometry.hpp"

#include <algorithm>
#include <cmath>

#include "coopnav/obs/layout.hpp"

namespace coopnav {
namespace {

constexpr double kTwoPi = 6.283185307179586476925;

}  // namespace

double DirectionalClearance(const float* ranges, int num_rays, double angle, double half_width,
                            double contact_half_width, double no_return) {
  const double contact = contact_half_width > 0.0 ? std::min(contact_half_width, half_width) : half_width;
  const double margin = half_width - contact;
  double m = std::numeric_limits<double>::infinity();
  for (int i = 0; i < num_rays; ++i) {
    const double delta = std::remainder(kTwoPi * i / num_rays - angle, kTwoPi);
    if (std::abs(delta) >= kTwoPi / 4) continue;
    const double r = ranges[i];
    // A hit counts inside the full corridor only if passing it would bring the UAV more than the
    // margin (half_width - contact_half_width) closer than it is now; the body's own width always.
    const double width = std::min(half_width, std::max(contact, r - margin));
    if (r * std::abs(std::sin(delta)) < width) m = std::min(m, r >= no_return ? no_return : r * std::cos(delta));
  }
  return std::isfinite(m) ? m : 0.0;
}

double DirectionalClearance(const float* ranges, int num_rays, double angle, const BodyCorridor& corridor,
                            double no_return) {
  return DirectionalClearance(ranges, num_rays, angle, corridor.half_width, corridor.contact_half_width, no_return);
}

bool InLineOfSight(const float* ranges, int num_rays, double lidar_range, const Eigen::Vector2d& to,
                   const BodyCorridor& corridor, bool beyond_range) {
  const double no_return = beyond_range ? lidar_range : std::numeric_limits<double>::infinity();
  return DirectionalClearance(ranges, num_rays, std::atan2(to.y(), to.x()), corridor, no_return) >=
         std::min(to.norm(), lidar_range);
}

void OpeningDirections(const float* ranges, int num_rays, double depth, double min_width, std::vector<double>* angles) {
  angles->clear();
  int start = -1;  // a ray with a return nearer than depth: runs of deep rays begin after it
  for (int i = 0; i < num_rays && start < 0; ++i)
    if (ranges[i] < depth) start = i;
  if (start < 0) return;  // open all round
  const auto hit = [&](int ray) {
    const double a = kTwoPi * ray / num_rays;
    return Eigen::Vector2d(ranges[ray] * std::cos(a), ranges[ray] * std::sin(a));
  };
  for (int i = 1; i < num_rays;) {
    if (ranges[(start + i) % num_rays] < depth) {
      ++i;
      continue;
    }
    int length = 0;
    while (i + length < num_rays && ranges[(start + i + length) % num_rays] >= depth) ++length;
    const int first = (start + i) % num_rays;
    const Eigen::Vector2d a = hit((start + i - 1) % num_rays), b = hit((start + i + length) % num_rays);
    if ((a - b).norm() >= min_width) {
      const Eigen::Vector2d middle = 0.5 * (a + b);
      double angle = std::atan2(middle.y(), middle.x());
      if (angle < 0.0) angle += kTwoPi;
      // A run wider than half a turn (open space beside a wall) has its chord behind the UAV:
      // fly the middle of the run instead.
      const double into_run = std::remainder(angle - kTwoPi * first / num_rays, kTwoPi);
      if (into_run < 0.0 || into_run > kTwoPi * (length - 1) / num_rays)
        angle = std::fmod(kTwoPi * (first + 0.5 * (length - 1)) / num_rays, kTwoPi);
      angles->push_back(angle);
    }
    i += length;
  }
}

void PassageSectors(const float* ranges, int num_rays, double lidar_range, double half_width, float* out,
                    std::vector<Eigen::Vector2d>* points) {
  points->clear();
  for (int i = 0; i < num_rays; ++i) {
    if (ranges[i] >= lidar_range) continue;
    const double a = kTwoPi * i / num_rays;
    points->emplace_back(ranges[i] * std::cos(a), ranges[i] * std::sin(a));
  }
  const double sector = kTwoPi / kNumSectors;
  for (int k = 0; k < kNumSectors; ++k) {
    double best = 0.0;
    for (int j = 0; j < kPassageDirections && best < lidar_range; ++j) {
      const double angle = sector * (k + (j + 0.5) / kPassageDirections);
      const double c = std::cos(angle), s = std::sin(angle);
      double free = lidar_range;
      for (const Eigen::Vector2d& p : *points) {
        const double along = p.x() * c + p.y() * s;
        if (along > 0.0 && along < free && std::abs(p.y() * c - p.x() * s) < half_width) free = along;
      }
      best = std::max(best, free);
    }
    out[k] = static_cast<float>(best / lidar_range);
  }
}

}  // namespace coopnav
