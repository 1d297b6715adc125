#include "coopnav/env/planning.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "coopnav/core/error.hpp"
#include "env/geometry2d.hpp"

namespace coopnav {

double StaticDistance2D(const Scenario& scenario, const Eigen::Vector2d& p, double z) {
  double d = std::numeric_limits<double>::infinity();
  for (const auto& b : scenario.boxes) {
    const detail::Rect2 r = detail::RectOf(b);
    if (z >= r.z_lo && z <= r.z_hi) d = std::min(d, detail::SignedDistance(r, p));
  }
  for (const auto& c : scenario.cylinders) {
    const detail::Circle2 circle = detail::CircleOf(c, scenario);
    if (z >= circle.z_lo && z <= circle.z_hi) d = std::min(d, detail::SignedDistance(circle, p));
  }
  // Boundary: distance to the inside faces of the bounds.
  d = std::min({d, p.x() - scenario.bounds_min.x(), scenario.bounds_max.x() - p.x(), p.y() - scenario.bounds_min.y(),
                scenario.bounds_max.y() - p.y()});
  return d;
}

double SweptDistance(const MovingObstacle& m, const Eigen::Vector3d& p) {
  // p - centre(t) = a + b t for t in [0, 1]; the box's half edges h.
  const Eigen::Vector3d a = p - m.from, b = m.from - m.to, h = 0.5 * m.size;
  auto squared = [&](double t) {
    return ((a + b * t).cwiseAbs() - h).cwiseMax(0.0).squaredNorm();
  };
  // The pieces end where some |a_k + b_k t| crosses h_k.
  std::vector<double> knots = {0.0, 1.0};
  for (int k = 0; k < 3; ++k) {
    if (b[k] == 0) continue;
    for (const double side : {-h[k], h[k]}) {
      const double t = (side - a[k]) / b[k];
      if (t > 0 && t < 1) knots.push_back(t);
    }
  }
  std::sort(knots.begin(), knots.end());
  double best = std::numeric_limits<double>::infinity();
  for (const double t : knots) best = std::min(best, squared(t));
  for (std::size_t i = 0; i + 1 < knots.size(); ++i) {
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

OccupancyGrid::OccupancyGrid(const Scenario& scenario, double z, double inflate, double cell)
    : origin_(scenario.bounds_min.head<2>()), cell_(cell) {
  COOPNAV_THROW_UNLESS(cell > 0, "OccupancyGrid: cell size must be positive, got " << cell);
  const Eigen::Vector2d ext = scenario.bounds_max.head<2>() - origin_;
  nx_ = std::max(1, static_cast<int>(std::ceil(ext.x() / cell - 1e-9)));
  ny_ = std::max(1, static_cast<int>(std::ceil(ext.y() / cell - 1e-9)));
  COOPNAV_THROW_UNLESS(static_cast<double>(nx_) * ny_ <= 4e7, "OccupancyGrid: grid of " << nx_ << " x " << ny_ << " cells is too large");
  blocked_.assign(static_cast<std::size_t>(nx_) * ny_, 0);
  for (int iy = 0; iy < ny_; ++iy)
    for (int ix = 0; ix < nx_; ++ix)
      blocked_[static_cast<std::size_t>(iy) * nx_ + ix] = StaticDistance2D(scenario, CenterOf(ix, iy), z) <= inflate;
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
  const std::size_t n = static_cast<std::size_t>(nx_) * ny_;
  auto index = [&](int ix, int iy) { return static_cast<std::size_t>(iy) * nx_ + ix; };
  std::vector<double> cost(n, std::numeric_limits<double>::infinity());
  std::vector<int> parent(n, -1);
  std::vector<char> closed(n, 0);
  auto heuristic = [&](int ix, int iy) {
    const double dx = std::abs(ix - g.x()), dy = std::abs(iy - g.y());
    return (dx + dy + (std::sqrt(2.0) - 2.0) * std::min(dx, dy)) * cell_;
  };
  using Entry = std::pair<double, int>;  // (f, cell index); ties broken by index: deterministic
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  cost[index(s.x(), s.y())] = 0;
  open.push({heuristic(s.x(), s.y()), static_cast<int>(index(s.x(), s.y()))});
  const int goal_index = static_cast<int>(index(g.x(), g.y()));
  while (!open.empty()) {
    const int cur = open.top().second;
    open.pop();
    if (closed[cur]) continue;
    closed[cur] = 1;
    if (cur == goal_index) break;
    const int cx = cur % nx_, cy = cur / nx_;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const int x = cx + dx, y = cy + dy;
        if (x < 0 || y < 0 || x >= nx_ || y >= ny_ || Blocked(x, y)) continue;
        // No corner cutting: a diagonal move needs both orthogonal neighbours free.
        if (dx != 0 && dy != 0 && (Blocked(cx + dx, cy) || Blocked(cx, cy + dy))) continue;
        const std::size_t ni = index(x, y);
        const double c = cost[cur] + ((dx != 0 && dy != 0) ? std::sqrt(2.0) : 1.0) * cell_;
        if (c < cost[ni]) {
          cost[ni] = c;
          parent[ni] = cur;
          open.push({c + heuristic(x, y), static_cast<int>(ni)});
        }
      }
    }
  }
  if (!closed[goal_index]) return std::nullopt;
  GridPath path;
  for (int c = goal_index; c != -1; c = parent[c]) path.points.push_back(CenterOf(c % nx_, c / nx_));
  std::reverse(path.points.begin(), path.points.end());
  // Replace the end cells' centres by the exact start and goal.
  path.points.front() = start;
  path.points.back() = goal;
  for (std::size_t i = 1; i < path.points.size(); ++i) path.length += (path.points[i] - path.points[i - 1]).norm();
  return path;
}

}  // namespace coopnav
