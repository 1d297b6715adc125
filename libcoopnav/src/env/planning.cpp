#include "coopnav/env/planning.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>

#include "coopnav/core/error.hpp"
#include "env/geometry2d.hpp"
#include "env/grid_search.hpp"

namespace coopnav {

double StaticDistance2D(const Scenario& scenario, const Eigen::Vector2d& p, double z) {
  return detail::CrossSection(scenario, z).Distance(p);
}

double SweptDistance(const MovingObstacle& m, const Eigen::Vector3d& p) {
  // p - centre(t) = a + b t for t in [0, 1]; the box's half edges h.
  const Eigen::Vector3d a = p - m.from, b = m.from - m.to, h = 0.5 * m.size;
  auto squared = [&](double t) {
    return ((a + b * t).cwiseAbs() - h).cwiseMax(0.0).squaredNorm();
  };
  // The pieces end where some |a_k + b_k t| crosses h_k.
  std::array<double, 8> knots;
  std::size_t n = 0;
  knots[n++] = 0.0;
  knots[n++] = 1.0;
  for (int k = 0; k < 3; ++k) {
    if (b[k] == 0) continue;
    for (const double side : {-h[k], h[k]}) {
      const double t = (side - a[k]) / b[k];
      if (t > 0 && t < 1) knots[n++] = t;
    }
  }
  std::sort(knots.begin(), knots.begin() + n);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) best = std::min(best, squared(knots[i]));
  for (std::size_t i = 0; i + 1 < n; ++i) {
    // Within a piece the outside axes and their signs are fixed, so the minimum of
    // sum_k (s_k (a_k + b_k t) - h_k)^2 is where its derivative vanishes.
    const double mid = 0.5 * (knots[i] + knots[i + 1]);
    double num = 0, den = 0;
    for (int k = 0; k < 3; ++k) {
      const double x = a[k] + b[k] * mid;
      if (std::abs(x) <= h[k]) continue;
      const double sign = x > 0 ? 1.0 : -1.0;
      num += sign * b[k] * (sign * a[k] - h[k]);
      den += b[k] * b[k];
    }
    if (den > 0) best = std::min(best, squared(std::clamp(-num / den, knots[i], knots[i + 1])));
  }
  return std::sqrt(best);
}

namespace {

// The x-range (metres) of the row at height y inside `r` grown by `grow` on every side (a
// negative `grow` shrinks it); lo > hi when the row misses it.
std::pair<double, double> RowSpan(const detail::Rect2& r, double y, double grow) {
  double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
  const double dy = y - r.center.y();
  // |alpha dx + beta| <= limit for the two local axes, dx = x - centre.
  auto clip = [&](double alpha, double beta, double limit) {
    if (limit < 0) {
      lo = 1, hi = 0;
    } else if (alpha == 0) {
      if (std::abs(beta) > limit) lo = 1, hi = 0;
    } else {
      double a = (-limit - beta) / alpha, b = (limit - beta) / alpha;
      if (a > b) std::swap(a, b);
      lo = std::max(lo, a);
      hi = std::min(hi, b);
    }
  };
  clip(r.c, r.s * dy, r.half.x() + grow);
  clip(-r.s, r.c * dy, r.half.y() + grow);
  return {r.center.x() + lo, r.center.x() + hi};
}

std::pair<double, double> RowSpan(const detail::Circle2& c, double y, double grow) {
  const double radius = c.radius + grow, dy = y - c.center.y();
  if (radius < 0 || std::abs(dy) > radius) return {1, 0};
  const double half = std::sqrt(radius * radius - dy * dy);
  return {c.center.x() - half, c.center.x() + half};
}

// Half the y extent of each footprint grown by `grow`.
double HalfHeight(const detail::Rect2& r, double grow) {
  return std::abs(r.s) * r.half.x() + std::abs(r.c) * r.half.y() + grow * (std::abs(r.s) + std::abs(r.c));
}
double HalfHeight(const detail::Circle2& c, double grow) { return c.radius + grow; }

}  // namespace

OccupancyGrid::OccupancyGrid(const Scenario& scenario, double z, double inflate, double cell)
    : origin_(scenario.bounds_min.head<2>()), cell_(cell) {
  COOPNAV_THROW_UNLESS(cell > 0, "OccupancyGrid: cell size must be positive, got " << cell);
  const Eigen::Vector2d ext = scenario.bounds_max.head<2>() - origin_;
  nx_ = std::max(1, static_cast<int>(std::ceil(ext.x() / cell - 1e-9)));
  ny_ = std::max(1, static_cast<int>(std::ceil(ext.y() / cell - 1e-9)));
  COOPNAV_THROW_UNLESS(static_cast<double>(nx_) * ny_ <= 4e7, "OccupancyGrid: grid of " << nx_ << " x " << ny_ << " cells is too large");
  blocked_.assign(static_cast<std::size_t>(nx_) * ny_, 0);
  // A cell is blocked when its centre is within `inflate` of an obstacle or of the boundary:
  // CrossSection::Distance(centre) <= inflate, the minimum over every obstacle. Evaluating that at
  // every cell costs cells x obstacles (hours for a 1 km arena with 4096 obstacles), so each row
  // is filled obstacle by obstacle: a span that surely lies inside the obstacle is blocked
  // without evaluation, the cells of a span that may lie within `inflate` of it are evaluated
  // with the same SignedDistance, and the rest of the row is too far from it. The spans are
  // padded by `margin`, far above rounding, so the grid is the one of the per-cell minimum.
  const detail::CrossSection scene(scenario, z);
  const double margin = 0.25 * cell;
  const double outer = inflate + margin, inner = std::min(0.0, inflate) - margin;
  // Footprints in one list: index < rects.size() a rectangle, else a circle.
  const std::size_t num_rects = scene.rects.size(), num_shapes = num_rects + scene.circles.size();
  auto half_height = [&](std::size_t k) {
    return k < num_rects ? HalfHeight(scene.rects[k], outer) : HalfHeight(scene.circles[k - num_rects], outer);
  };
  auto center_y = [&](std::size_t k) {
    return k < num_rects ? scene.rects[k].center.y() : scene.circles[k - num_rects].center.y();
  };
  auto span = [&](std::size_t k, double y, double grow) {
    return k < num_rects ? RowSpan(scene.rects[k], y, grow) : RowSpan(scene.circles[k - num_rects], y, grow);
  };
  auto distance = [&](std::size_t k, const Eigen::Vector2d& p) {
    return k < num_rects ? detail::SignedDistance(scene.rects[k], p)
                         : detail::SignedDistance(scene.circles[k - num_rects], p);
  };
  // First and last cell index whose centre lies in [lo, hi] along one axis of n cells.
  auto cells = [&](double lo, double hi, double origin, int n) {
    const double a = std::ceil((lo - origin) / cell - 0.5), b = std::floor((hi - origin) / cell - 0.5);
    return std::pair<int, int>(static_cast<int>(std::clamp(a, 0.0, static_cast<double>(n))),
                               static_cast<int>(std::clamp(b, -1.0, static_cast<double>(n - 1))));
  };
  // The rows each shape may reach; shapes in the order of their first row.
  std::vector<int> first_row(num_shapes), last_row(num_shapes);
  std::vector<std::size_t> by_first_row;
  for (std::size_t k = 0; k < num_shapes; ++k) {
    const double h = half_height(k), cy = center_y(k);
    std::tie(first_row[k], last_row[k]) = cells(cy - h, cy + h, origin_.y(), ny_);
    if (first_row[k] <= last_row[k]) by_first_row.push_back(k);
  }
  std::stable_sort(by_first_row.begin(), by_first_row.end(),
                   [&](std::size_t a, std::size_t b) { return first_row[a] < first_row[b]; });
  std::size_t next_shape = 0;
  std::vector<std::size_t> active;
  std::vector<std::pair<int, int>> inside;  // (active) the span of each active shape blocked without evaluation
  std::vector<int> depth(static_cast<std::size_t>(nx_) + 1);
  for (int iy = 0; iy < ny_; ++iy) {
    char* row = &blocked_[static_cast<std::size_t>(iy) * nx_];
    const double y = CenterOf(0, iy).y();
    active.erase(std::remove_if(active.begin(), active.end(), [&](std::size_t k) { return last_row[k] < iy; }),
                 active.end());
    while (next_shape < by_first_row.size() && first_row[by_first_row[next_shape]] == iy) active.push_back(by_first_row[next_shape++]);
    for (int ix = 0; ix < nx_; ++ix) row[ix] = scene.BoundaryDistance(CenterOf(ix, iy)) <= inflate;
    std::fill(depth.begin(), depth.end(), 0);
    inside.resize(active.size());
    for (std::size_t j = 0; j < active.size(); ++j) {
      const auto [lo, hi] = span(active[j], y, inner);
      inside[j] = lo <= hi ? cells(lo, hi, origin_.x(), nx_) : std::pair<int, int>(nx_, -1);
      if (inside[j].first <= inside[j].second) {
        ++depth[static_cast<std::size_t>(inside[j].first)];
        --depth[static_cast<std::size_t>(inside[j].second) + 1];
      }
    }
    for (int ix = 0, d = 0; ix < nx_; ++ix) {
      d += depth[static_cast<std::size_t>(ix)];
      if (d > 0) row[ix] = 1;
    }
    for (std::size_t j = 0; j < active.size(); ++j) {
      const auto [lo, hi] = span(active[j], y, outer);
      if (!(lo <= hi)) continue;
      const auto [a, b] = cells(lo, hi, origin_.x(), nx_);
      for (int ix = a; ix <= b; ++ix) {
        if (ix == inside[j].first && inside[j].first <= inside[j].second) ix = inside[j].second + 1;  // skip its inside
        if (ix > b) break;
        if (!row[ix] && distance(active[j], CenterOf(ix, iy)) <= inflate) row[ix] = 1;
      }
    }
  }
}

double ReferenceGridCell(const Scenario& scenario) {
  const Eigen::Vector2d ext = scenario.bounds_max.head<2>() - scenario.bounds_min.head<2>();
  // OccupancyGrid's cell count for a cell c.
  auto cells = [&](double c) {
    return std::max(1.0, std::ceil(ext.x() / c - 1e-9)) * std::max(1.0, std::ceil(ext.y() / c - 1e-9));
  };
  if (cells(kReferenceCell) <= kMaxReferenceCells) return kReferenceCell;
  double c = std::max(kReferenceCell, std::sqrt(ext.x() * ext.y() / kMaxReferenceCells));
  while (cells(c) > kMaxReferenceCells) c *= 1.001;  // the rounding up of the edges: a few steps
  return c;
}

FreeSpace::FreeSpace(const OccupancyGrid& grid) : grid_(grid) {
  const int nx = grid.nx(), ny = grid.ny();
  std::vector<int> parent;
  auto find = [&](int r) {
    while (parent[r] != r) r = parent[r] = parent[parent[r]];
    return r;
  };
  row_begin_.push_back(0);
  for (int iy = 0; iy < ny; ++iy) {
    const int first = static_cast<int>(run_begin_.size());
    for (int ix = 0; ix < nx;) {
      if (grid.Blocked(ix, iy)) {
        ++ix;
        continue;
      }
      const int begin = ix;
      while (ix < nx && !grid.Blocked(ix, iy)) ++ix;
      run_begin_.push_back(begin);
      run_end_.push_back(ix);
      parent.push_back(static_cast<int>(parent.size()));
    }
    row_begin_.push_back(static_cast<int>(run_begin_.size()));
    if (iy == 0) continue;
    // Join each run with the runs of the row below that share a column (4-connectivity).
    int below = row_begin_[static_cast<std::size_t>(iy) - 1];
    for (int r = first; r < row_begin_.back(); ++r) {
      while (below < first && run_end_[below] <= run_begin_[r]) ++below;
      for (int b = below; b < first && run_begin_[b] < run_end_[r]; ++b) {
        const int x = find(r), y = find(b);
        if (x != y) parent[std::max(x, y)] = std::min(x, y);
      }
    }
  }
  component_.assign(parent.size(), -1);
  std::vector<int> label(parent.size(), -1);
  for (std::size_t r = 0; r < parent.size(); ++r) {
    const int root = find(static_cast<int>(r));
    if (label[root] < 0) label[root] = num_components_++;
    component_[r] = label[root];
  }
}

int FreeSpace::Component(const Eigen::Vector2i& cell) const {
  const auto begin = run_begin_.begin() + row_begin_[cell.y()], end = run_begin_.begin() + row_begin_[cell.y() + 1];
  // The last run of the row starting at or before the cell.
  const auto it = std::upper_bound(begin, end, cell.x());
  if (it == begin) return -1;
  const std::size_t r = static_cast<std::size_t>(it - run_begin_.begin()) - 1;
  return cell.x() < run_end_[r] ? component_[r] : -1;
}

bool FreeSpace::Connected(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
  const int ca = Component(grid_.CellOf(a));
  return ca >= 0 && ca == Component(grid_.CellOf(b));
}

Eigen::Vector2i OccupancyGrid::CellOf(const Eigen::Vector2d& p) const {
  const Eigen::Vector2d q = (p - origin_) / cell_;
  return {std::clamp(static_cast<int>(std::floor(q.x())), 0, nx_ - 1), std::clamp(static_cast<int>(std::floor(q.y())), 0, ny_ - 1)};
}

Eigen::Vector2d OccupancyGrid::CenterOf(int ix, int iy) const {
  return origin_ + cell_ * Eigen::Vector2d(ix + 0.5, iy + 0.5);
}

bool OccupancyGrid::BlockedAt(const Eigen::Vector2d& p) const {
  const Eigen::Vector2i c = CellOf(p);
  return Blocked(c.x(), c.y());
}

std::optional<GridPath> OccupancyGrid::ShortestPath(const Eigen::Vector2d& start, const Eigen::Vector2d& goal) const {
  const Eigen::Vector2i s = CellOf(start), g = CellOf(goal);
  if (Blocked(s.x(), s.y()) || Blocked(g.x(), g.y())) return std::nullopt;
  detail::GridSearchScratch scratch;
  std::vector<int> cells;
  detail::GridAStar(
      nx_, ny_, cell_, s.y() * nx_ + s.x(), g.y() * nx_ + g.x(),
      [this](int index, double) {
        return blocked_[static_cast<std::size_t>(index)] ? std::numeric_limits<double>::infinity() : 0.0;
      },
      &scratch, &cells);
  if (cells.empty()) return std::nullopt;
  GridPath path;
  for (const int c : cells) path.points.push_back(CenterOf(c % nx_, c / nx_));
  // Replace the end cells' centres by the exact start and goal.
  path.points.front() = start;
  path.points.back() = goal;
  for (std::size_t i = 1; i < path.points.size(); ++i) path.length += (path.points[i] - path.points[i - 1]).norm();
  return path;
}

}  // namespace coopnav
