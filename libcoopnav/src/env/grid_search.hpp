// 8-connected A* over a row-major grid of square cells, shared by the ground-truth occupancy
// grid (env/planning) and a UAV's own sensed map (intervention/planned_escape). Private to the library.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

#include "coopnav/env/planning.hpp"  // detail::GridSearchScratch

namespace coopnav::detail {

// The cheapest path of cells from `start` to `goal` (indices iy * nx + ix), start and goal
// included, into `path` (cleared first; empty when the goal cannot be reached). A move of length
// `step` (cell or sqrt(2) cell) into `cell` costs step + extra_cost(cell, step), the extra cost
// (m) being >= 0, or infinity for a cell that cannot be entered; so the octile heuristic stays
// admissible. No corner cutting: a diagonal move needs both orthogonal neighbours enterable.
// Ties are broken by cell index, so the result is deterministic. The two multiply-adds are
// explicit std::fma: the rounding must not depend on the compiler's contraction choices.
template <class ExtraCost>
void GridAStar(int nx, int ny, double cell, int start, int goal, ExtraCost&& extra_cost, GridSearchScratch* scratch,
               std::vector<int>* path) {
  const std::size_t n = static_cast<std::size_t>(nx) * ny;
  const int gx = goal % nx, gy = goal / nx;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double>& cost = scratch->cost;
  std::vector<int>& parent = scratch->parent;
  std::vector<char>& closed = scratch->closed;
  std::vector<std::pair<double, int>>& open = scratch->open;
  cost.assign(n, inf);
  parent.assign(n, -1);
  closed.assign(n, 0);
  open.clear();
  const std::greater<std::pair<double, int>> later;  // the heap order of a min-priority queue
  auto octile = [&](int ix, int iy) {  // in cells
    const double dx = std::abs(ix - gx), dy = std::abs(iy - gy);
    return std::fma(std::sqrt(2.0) - 2.0, std::min(dx, dy), dx + dy);
  };
  auto enterable = [&](int x, int y) { return extra_cost(y * nx + x, cell) < inf; };
  auto push = [&](double f, int index) {
    open.emplace_back(f, index);
    std::push_heap(open.begin(), open.end(), later);
  };
  cost[start] = 0;
  push(octile(start % nx, start / nx) * cell, start);
  while (!open.empty()) {
    const int cur = open.front().second;
    std::pop_heap(open.begin(), open.end(), later);
    open.pop_back();
    if (closed[cur]) continue;
    closed[cur] = 1;
    if (cur == goal) break;
    const int cx = cur % nx, cy = cur / nx;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const int x = cx + dx, y = cy + dy;
        if (x < 0 || y < 0 || x >= nx || y >= ny) continue;
        const bool diagonal = dx != 0 && dy != 0;
        const int ni = y * nx + x;
        const double extra = extra_cost(ni, (diagonal ? std::sqrt(2.0) : 1.0) * cell);
        if (!(extra < inf)) continue;
        if (diagonal && (!enterable(cx + dx, cy) || !enterable(cx, cy + dy))) continue;
        const double c = std::fma(diagonal ? std::sqrt(2.0) : 1.0, cell, cost[cur]) + extra;
        if (c < cost[ni]) {
          cost[ni] = c;
          parent[ni] = cur;
          push(std::fma(octile(x, y), cell, c), ni);
        }
      }
    }
  }
  path->clear();
  if (!closed[goal]) return;
  for (int c = goal; c != -1; c = parent[c]) path->push_back(c);
  std::reverse(path->begin(), path->end());
}

}  // namespace coopnav::detail
