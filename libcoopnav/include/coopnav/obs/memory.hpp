// Visitation memory (paper Section "Local Optima Diagnosis", visited-state memory): a per-agent
// visit-count grid over the horizontal plane and a sliding window of the last W positions, from
// which the four memory features of the observation (indices 25-28) are computed.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "coopnav/obs/layout.hpp"

namespace coopnav {

struct MemoryConfig {
  double cell = 1.0;         // m, edge of a visit-grid cell (S6)
  int window = 30;           // W, steps of the sliding window (S6, S8)
  double span_scale = 4.0;   // m, the span feature is span / span_scale, clipped to 1 (S6)
  double rho_target = 0.35;  // rho_0, target unique-cell ratio (S7 loop penalty, S8 repeat)
};

// Unique-cell ratio rho of a cell sequence (oldest first). Consecutive repeats are collapsed
// first, so rho = unique cells / cell entries: a straight flight (which can never re-enter a
// convex cell) has rho = 1 at any speed, and hovering in one cell too (that is C_hover's job),
// while flying back and forth over the same cells drives rho towards 0. An empty sequence has 1.
double UniqueCellRatio(const std::vector<Eigen::Vector2i>& cells);

// Span of a horizontal trajectory: the diagonal of its axis-aligned bounding box, metres.
double TrajectorySpan(const std::vector<Eigen::Vector2d>& points);

// 1/sqrt(n + 1) for a cell visited n times before (novelty of S6 index 25 and of S7).
double CountNovelty(int previous_visits);

class VisitMemory {
 public:
  // The grid covers the horizontal bounds [bounds_min, bounds_max].
  VisitMemory(const Eigen::Vector2d& bounds_min, const Eigen::Vector2d& bounds_max, const MemoryConfig& config);

  const MemoryConfig& config() const { return config_; }

  // Clears counts and window, then visits `position` (the episode's first step).
  void Reset(const Eigen::Vector3d& position);
  // Records one control step at `position`: the cell count increments and the window slides.
  // Does not allocate.
  void Visit(const Eigen::Vector3d& position);

  bool Contains(const Eigen::Vector2d& p) const;
  Eigen::Vector2i CellOf(const Eigen::Vector2d& p) const;  // clamped into the grid
  // Visits of the cell holding p (points outside the grid are clamped onto it).
  int Count(const Eigen::Vector2d& p) const;

  // Visits of the current cell before the current step (n of S7).
  int current_previous_visits() const { return current_previous_visits_; }
  double Novelty() const { return CountNovelty(current_previous_visits_); }
  double UniqueRatio() const;  // rho over the window
  double Span() const;         // metres, over the window
  // The four memory features (indices 25-28); `intervention_active` comes from the monitor.
  MemoryFeatures Features(bool intervention_active) const;

  int window_size() const { return static_cast<int>(window_cells_.size()); }
  bool window_full() const { return window_size() >= config_.window; }
  // Window positions, oldest first (horizontal, metres).
  const std::vector<Eigen::Vector2d>& window_positions() const { return window_positions_; }
  const std::vector<Eigen::Vector2i>& window_cells() const { return window_cells_; }

 private:
  MemoryConfig config_;
  Eigen::Vector2d origin_;
  int nx_ = 1, ny_ = 1;
  std::vector<int> counts_;                     // (nx * ny) visits per cell
  std::vector<Eigen::Vector2d> window_positions_;  // (<= W) oldest first
  std::vector<Eigen::Vector2i> window_cells_;      // (<= W) oldest first
  int current_previous_visits_ = 0;
};

}  // namespace coopnav
