#include "coopnav/intervention/sensed_map.hpp"

#include <algorithm>
#include <cmath>

#include "coopnav/core/error.hpp"

namespace coopnav {
namespace {

constexpr double kTwoPi = 2.0 * M_PI;
// Neighbouring returns closer together than this times their range are one surface (Integrate).
constexpr double kConnectRatio = 0.15;

}  // namespace

SensedMap::SensedMap(const Eigen::Vector2d& bounds_min, const Eigen::Vector2d& bounds_max, double cell)
    : origin_(bounds_min), cell_(cell) {
  COOPNAV_THROW_UNLESS(cell_ > 0.0, "SensedMap: the cell must be > 0 m, got " << cell_);
  const Eigen::Vector2d extent = bounds_max - bounds_min;
  nx_ = std::max(1, static_cast<int>(std::ceil(extent.x() / cell_)));
  ny_ = std::max(1, static_cast<int>(std::ceil(extent.y() / cell_)));
  COOPNAV_THROW_UNLESS(static_cast<double>(nx_) * ny_ <= 1 << 24,
                       "SensedMap: " << nx_ << " x " << ny_ << " cells of " << cell_
                                     << " m; use a larger planner cell for this arena");
  const std::size_t n = static_cast<std::size_t>(nx_) * ny_;
  occupied_cell_.assign(n, 0);
  hit_scan_.assign(n, 0);
}

void SensedMap::Reset() {
  for (const int c : occupied_) occupied_cell_[c] = 0;
  occupied_.clear();
  scan_ = 0;
}

int SensedMap::IndexOf(const Eigen::Vector2d& p) const {
  const double fx = std::floor((p.x() - origin_.x()) / cell_), fy = std::floor((p.y() - origin_.y()) / cell_);
  if (!(fx >= 0 && fy >= 0 && fx < nx_ && fy < ny_)) return -1;
  return static_cast<int>(fy) * nx_ + static_cast<int>(fx);
}

Eigen::Vector2d SensedMap::CenterOf(int index) const {
  return origin_ + cell_ * Eigen::Vector2d(index % nx_ + 0.5, index / nx_ + 0.5);
}

bool SensedMap::Occupied(const Eigen::Vector2d& p) const {
  const int c = IndexOf(p);
  return c >= 0 && occupied_cell_[c];
}

void SensedMap::Rays(int num_rays) {
  if (static_cast<int>(ray_directions_.size()) == num_rays) return;
  ray_directions_.resize(num_rays);
  for (int i = 0; i < num_rays; ++i) {
    const double a = kTwoPi * i / num_rays;
    ray_directions_[i] = Eigen::Vector2d(std::cos(a), std::sin(a));
  }
}

void SensedMap::Mark(const Eigen::Vector2d& p) {
  // A return on the arena's boundary can land a rounding error outside the grid: it marks the
  // edge cell it belongs to.
  const double fx = std::floor((p.x() - origin_.x()) / cell_), fy = std::floor((p.y() - origin_.y()) / cell_);
  if (!(fx >= -1 && fy >= -1 && fx <= nx_ && fy <= ny_)) return;
  const int c = static_cast<int>(std::clamp(fy, 0.0, ny_ - 1.0)) * nx_ + static_cast<int>(std::clamp(fx, 0.0, nx_ - 1.0));
  hit_scan_[c] = scan_;
  if (!occupied_cell_[c]) {
    occupied_cell_[c] = 1;
    occupied_.push_back(c);
  }
}

void SensedMap::Integrate(const Eigen::Vector2d& position, const float* ranges, int num_rays, double lidar_range,
                          const std::vector<Eigen::Vector2d>& skip, double skip_radius) {
  Rays(num_rays);
  ++scan_;
  // Returns of neighbouring rays that lie closer together than kConnectRatio times their range
  // are one surface: the cells between them are marked too. A wall seen at a grazing angle is
  // otherwise a row of returns up to a metre apart (0.72 degrees between rays), and the cells
  // between them, never seen, would count as free. A depth step (a box before a wall) is
  // farther apart than that; a later scan that sees through a joined gap clears it.
  bool previous = false;
  Eigen::Vector2d last = Eigen::Vector2d::Zero();
  for (int k = 0; k <= num_rays; ++k) {
    const int i = k % num_rays;
    if (ranges[i] >= lidar_range) {  // no return
      previous = false;
      continue;
    }
    const Eigen::Vector2d hit = position + static_cast<double>(ranges[i]) * ray_directions_[i];
    const bool on_skipped = std::any_of(skip.begin(), skip.end(), [&](const Eigen::Vector2d& c) {
      return (hit - c).squaredNorm() <= skip_radius * skip_radius;
    });
    if (on_skipped) {  // a teammate, not a wall: neither marked nor joined to its neighbours
      previous = false;
      continue;
    }
    if (k < num_rays) Mark(hit);
    if (previous) {
      const double gap = (hit - last).norm();
      if (gap > 0.5 * cell_ && gap < kConnectRatio * ranges[i]) {
        const int steps = static_cast<int>(std::ceil(gap / (0.5 * cell_)));
        for (int j = 1; j < steps; ++j) Mark(last + (hit - last) * (static_cast<double>(j) / steps));
      }
    }
    previous = true;
    last = hit;
  }
}

void SensedMap::ClearSeenThrough(const Eigen::Vector2d& position, const float* ranges, int num_rays,
                                 double lidar_range) {
  // A cell is seen through when the ray nearest its centre (which passes within
  // dist * pi / num_rays of it, well inside the cell) reads two cells' length beyond it (one is
  // not enough: a ray grazing a wall at a few degrees passes a wall cell's centre 0.02 m in front
  // of the face and meets the face 0.2-0.3 m farther on). Cells with a return in this scan stay:
  // a ray grazing a wall can pass a wall cell's centre.
  std::size_t kept = 0;
  for (const int c : occupied_) {
    bool keep = true;
    if (hit_scan_[c] != scan_) {
      const Eigen::Vector2d v = CenterOf(c) - position;
      const double dist = v.norm();
      if (dist + cell_ < lidar_range) {
        double a = std::atan2(v.y(), v.x());
        if (a < 0) a += kTwoPi;
        const int ray = static_cast<int>(std::lround(a / kTwoPi * num_rays)) % num_rays;
        keep = ranges[ray] <= dist + 2.0 * cell_;
      }
    }
    if (keep)
      occupied_[kept++] = c;
    else
      occupied_cell_[c] = 0;
  }
  occupied_.resize(kept);
}

}  // namespace coopnav
