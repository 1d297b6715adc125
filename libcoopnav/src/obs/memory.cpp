#include "coopnav/obs/memory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "coopnav/core/error.hpp"

namespace coopnav {

double UniqueCellRatio(const std::vector<Eigen::Vector2i>& cells) {
  if (cells.empty()) return 1.0;
  // A window holds at most W cells: a quadratic uniqueness test is cheaper than a hash set and
  // does not allocate.
  int entries = 0, unique = 0;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i > 0 && cells[i] == cells[i - 1]) continue;  // still in the same cell
    ++entries;
    bool seen = false;
    for (std::size_t j = 0; j < i && !seen; ++j) seen = cells[j] == cells[i];
    unique += seen ? 0 : 1;
  }
  return static_cast<double>(unique) / entries;
}

double TrajectorySpan(const std::vector<Eigen::Vector2d>& points) {
  if (points.empty()) return 0.0;
  Eigen::Vector2d lo = points.front(), hi = points.front();
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return (hi - lo).norm();
}

double CountNovelty(int previous_visits) { return 1.0 / std::sqrt(static_cast<double>(previous_visits) + 1.0); }

VisitMemory::VisitMemory(const Eigen::Vector2d& bounds_min, const Eigen::Vector2d& bounds_max,
                         const MemoryConfig& config)
    : config_(config), origin_(bounds_min) {
  COOPNAV_THROW_UNLESS(config.cell > 0.0, "memory: cell must be positive, got " << config.cell);
  COOPNAV_THROW_UNLESS(config.window >= 1, "memory: window must be >= 1, got " << config.window);
  const Eigen::Vector2d extent = bounds_max - bounds_min;
  COOPNAV_THROW_UNLESS(extent.x() > 0.0 && extent.y() > 0.0, "memory: empty bounds");
  nx_ = std::max(1, static_cast<int>(std::ceil(extent.x() / config.cell)));
  ny_ = std::max(1, static_cast<int>(std::ceil(extent.y() / config.cell)));
  counts_.assign(static_cast<std::size_t>(nx_) * ny_, 0);
  window_positions_.reserve(config.window + 1);
  window_cells_.reserve(config.window + 1);
}

void VisitMemory::Reset(const Eigen::Vector3d& position) {
  std::fill(counts_.begin(), counts_.end(), 0);
  window_positions_.clear();
  window_cells_.clear();
  Visit(position);
}

void VisitMemory::Visit(const Eigen::Vector3d& position) {
  const Eigen::Vector2d p = position.head<2>();
  const Eigen::Vector2i c = CellOf(p);
  int& count = counts_[static_cast<std::size_t>(c.y()) * nx_ + c.x()];
  current_previous_visits_ = count;
  ++count;
  if (window_size() >= config_.window) {
    window_positions_.erase(window_positions_.begin());
    window_cells_.erase(window_cells_.begin());
  }
  window_positions_.push_back(p);
  window_cells_.push_back(c);
}

bool VisitMemory::Contains(const Eigen::Vector2d& p) const {
  const Eigen::Vector2d q = (p - origin_) / config_.cell;
  return q.x() >= 0.0 && q.y() >= 0.0 && q.x() < nx_ && q.y() < ny_;
}

Eigen::Vector2i VisitMemory::CellOf(const Eigen::Vector2d& p) const {
  const Eigen::Vector2d q = (p - origin_) / config_.cell;
  const int ix = std::clamp(static_cast<int>(std::floor(q.x())), 0, nx_ - 1);
  const int iy = std::clamp(static_cast<int>(std::floor(q.y())), 0, ny_ - 1);
  return {ix, iy};
}

int VisitMemory::Count(const Eigen::Vector2d& p) const {
  const Eigen::Vector2i c = CellOf(p);
  return counts_[static_cast<std::size_t>(c.y()) * nx_ + c.x()];
}

double VisitMemory::UniqueRatio() const { return UniqueCellRatio(window_cells_); }
double VisitMemory::Span() const { return TrajectorySpan(window_positions_); }

MemoryFeatures VisitMemory::Features(bool intervention_active) const {
  MemoryFeatures f;
  f[kMemNovelty] = static_cast<float>(Novelty());
  f[kMemUniqueRatio] = static_cast<float>(UniqueRatio());
  f[kMemSpan] = static_cast<float>(std::min(1.0, Span() / config_.span_scale));
  f[kMemIntervention] = intervention_active ? 1.0f : 0.0f;
  return f;
}

}  // namespace coopnav
