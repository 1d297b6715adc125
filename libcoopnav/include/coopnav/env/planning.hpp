// A* on an occupancy grid of the static scene at flight altitude (S5 validation, SPL, tests).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <utility>
#include <vector>

#include "coopnav/env/scenario.hpp"

namespace coopnav {

namespace detail {
// The buffers of the library's A* (the occupancy grid's and the sensed map's), kept by a caller
// that searches often (the sensed map plans every few steps while an override runs) so that a
// search reuses them instead of allocating.
struct GridSearchScratch {
  std::vector<double> cost;
  std::vector<int> parent;
  std::vector<char> closed;
  std::vector<std::pair<double, int>> open;  // a binary heap on (f, cell index), smallest first
};
}  // namespace detail

struct GridPath {
  std::vector<Eigen::Vector2d> points;  // cell centres from start to goal, metres
  double length = 0.0;                  // metres, along the points (start and goal included)
};

// The free space at altitude `z` for a disc of `inflate` metres: a cell is blocked when its
// centre is closer than `inflate` to a static obstacle or to the boundary.
class OccupancyGrid {
 public:
  OccupancyGrid(const Scenario& scenario, double z, double inflate, double cell = 0.2);

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  double cell() const { return cell_; }
  bool Blocked(int ix, int iy) const { return blocked_[static_cast<std::size_t>(iy) * nx_ + ix] != 0; }
  bool BlockedAt(const Eigen::Vector2d& p) const;
  Eigen::Vector2i CellOf(const Eigen::Vector2d& p) const;
  Eigen::Vector2d CenterOf(int ix, int iy) const;

  // 8-connected A* (octile heuristic, no corner cutting); nullopt if no path.
  std::optional<GridPath> ShortestPath(const Eigen::Vector2d& start, const Eigen::Vector2d& goal) const;

 private:
  Eigen::Vector2d origin_;
  double cell_;
  int nx_, ny_;
  std::vector<char> blocked_;
};

// The cell (m) of the reference paths of SPL and SCT (task/rollout.hpp, ReferencePaths): 0.2 m,
// the validation's grid, unless the scenario's horizontal bounds would then hold more than
// kMaxReferenceCells cells; then the smallest cell (at least 0.2 m) whose grid holds no more (an
// A* over a 1 km arena's 25e6 cells took seconds per agent). Every built-in maze, and every
// arena up to 200 x 200 m, keeps 0.2 m. docs/task.md, "Metrics".
inline constexpr double kReferenceCell = 0.2;
inline constexpr double kMaxReferenceCells = 1e6;
double ReferenceGridCell(const Scenario& scenario);

// The connected parts of an occupancy grid's free cells, to ask many times whether ShortestPath
// would find a path (the scenario validation: one labelling of the grid instead of an A* search
// per agent of every pair). ShortestPath moves diagonally only where both orthogonal neighbours
// are free, so it reaches exactly the free cells 4-connected to its start. Free cells are kept as
// runs along each row, joined by union-find. `grid` must outlive this object.
class FreeSpace {
 public:
  explicit FreeSpace(const OccupancyGrid& grid);
  // ShortestPath(a, b).has_value(): both cells free and in one component.
  bool Connected(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;

 private:
  int Component(const Eigen::Vector2i& cell) const;  // -1 for a blocked cell

  const OccupancyGrid& grid_;
  std::vector<int> row_begin_;  // (ny + 1) first run of each row
  std::vector<int> run_begin_;  // (runs) first free cell of the run
  std::vector<int> run_end_;    // (runs) one past its last cell
  std::vector<int> component_;  // (runs) component label in [0, num_components)
  int num_components_ = 0;
};

// Signed distance in the horizontal plane at altitude z from p to the nearest static obstacle
// or boundary wall (negative inside). Used by the grid and by tests.
double StaticDistance2D(const Scenario& scenario, const Eigen::Vector2d& p, double z);

// Distance from p to the volume a moving obstacle's box sweeps between `from` and `to` (0 inside
// it), exact: the squared distance to the box at phase t is a convex piecewise quadratic in t,
// minimised on each of its pieces. Used by the validation (no start or goal in a sweep).
double SweptDistance(const MovingObstacle& m, const Eigen::Vector3d& p);

}  // namespace coopnav
