// Distances used by the scenario validation, against brute-force oracles.
#include <catch2/catch.hpp>

#include <cmath>

#include "coopnav/core/rng.hpp"
#include "coopnav/env/planning.hpp"

using namespace coopnav;

namespace {
// Distance from p to the box of half edges h centred at c.
double BoxDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& c, const Eigen::Vector3d& h) {
  return ((p - c).cwiseAbs() - h).cwiseMax(0.0).norm();
}
// The oracle: the box at 40001 phases along its segment.
constexpr int kSamples = 40000;
double SampledSweptDistance(const MovingObstacle& m, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= kSamples; ++i) {
    const double t = static_cast<double>(i) / kSamples;
    best = std::min(best, BoxDistance(p, m.from + t * (m.to - m.from), 0.5 * m.size));
  }
  return best;
}
}  // namespace

TEST_CASE("SweptDistance gives the hand-computed distances to a sweep", "[env][planning]") {
  MovingObstacle m;
  m.size = {1, 2, 3};
  m.from = {0, 0, 1.5};
  m.to = {10, 0, 1.5};
  CHECK(SweptDistance(m, {5, 0, 1.5}) == 0.0);                          // inside, mid-sweep
  CHECK(SweptDistance(m, {5, 3, 1.5}) == Approx(2.0));                  // beside it: 3 - 1
  CHECK(SweptDistance(m, {-2.5, 0, 1.5}) == Approx(2.0));               // behind the start: 2.5 - 0.5
  CHECK(SweptDistance(m, {12, 4, 1.5}) == Approx(std::hypot(1.5, 3)));  // off the far corner
  m.to = {10, 10, 1.5};                                                  // diagonal
  CHECK(SweptDistance(m, {5, 5, 1.5}) == 0.0);
  CHECK(SweptDistance(m, {10, 0, 1.5}) == Approx(4.25 * std::sqrt(2.0)));  // nearest at phase 0.525
}

TEST_CASE("SweptDistance matches the box sampled along its segment", "[env][planning]") {
  Rng rng(21);
  for (int trial = 0; trial < 200; ++trial) {
    MovingObstacle m;
    m.size = {rng.Uniform(0.1, 3), rng.Uniform(0.1, 3), rng.Uniform(0.1, 3)};
    m.from = {rng.Uniform(-10, 10), rng.Uniform(-10, 10), rng.Uniform(-3, 3)};
    m.to = m.from;
    // Some segments along an axis, some in a plane, some oblique.
    const int kind = trial % 3;
    for (int k = 0; k <= kind; ++k) m.to[(trial + k) % 3] += rng.Uniform(-12, 12);
    const Eigen::Vector3d p(rng.Uniform(-15, 15), rng.Uniform(-15, 15), rng.Uniform(-5, 5));
    const double exact = SweptDistance(m, p), sampled = SampledSweptDistance(m, p);
    INFO("trial " << trial << " exact " << exact << " sampled " << sampled);
    // The sampled minimum is over a subset of phases (never below the exact one) and its
    // nearest phase is within one sample step, so at most |to - from| / kSamples above it.
    CHECK(exact <= sampled + 1e-12);
    CHECK(exact >= sampled - (m.to - m.from).norm() / kSamples - 1e-12);
  }
}

namespace {
// A random static scene: rotated boxes (some below or above the altitude), cylinders, walls.
Scenario RandomScene(Rng& rng, int obstacles) {
  Scenario s;
  s.bounds_min = {rng.Uniform(-5, 5), rng.Uniform(-5, 5), 0};
  s.bounds_max = s.bounds_min + Eigen::Vector3d(rng.Uniform(6, 30), rng.Uniform(6, 30), 3);
  for (int k = 0; k < obstacles; ++k) {
    const Eigen::Vector2d c(rng.Uniform(s.bounds_min.x() - 2, s.bounds_max.x() + 2),
                            rng.Uniform(s.bounds_min.y() - 2, s.bounds_max.y() + 2));
    if (k % 3 == 2) {
      CylinderObstacle cyl;
      cyl.center = c;
      cyl.radius = rng.Uniform(0.05, 3);
      cyl.height = rng.Uniform() < 0.2 ? rng.Uniform(0.5, 1.7) : 0.0;  // some end below 1.8 m
      s.cylinders.push_back(cyl);
    } else {
      BoxObstacle b;
      b.center = {c.x(), c.y(), rng.Uniform() < 0.2 ? rng.Uniform(-1, 4) : 1.5};
      b.size = {rng.Uniform(0.02, 8), rng.Uniform(0.02, k % 3 == 1 ? 0.4 : 8), rng.Uniform(0.5, 3)};
      // Axis-aligned, quarter turns (cos or sin exactly 0 or 6e-17) and arbitrary yaws.
      const double kPi = 3.14159265358979323846;
      const int kind = static_cast<int>(rng.UniformInt(3));
      b.yaw = kind == 0 ? 0.0 : kind == 1 ? 0.5 * kPi * static_cast<double>(rng.UniformInt(4)) : rng.Uniform(-2 * kPi, 2 * kPi);
      s.boxes.push_back(b);
    }
  }
  return s;
}
}  // namespace

TEST_CASE("OccupancyGrid blocks exactly the cells whose centre is within the inflation of the scene", "[env][planning][astar]") {
  Rng rng(2121);
  for (int trial = 0; trial < 40; ++trial) {
    const Scenario s = RandomScene(rng, 1 + static_cast<int>(rng.UniformInt(12)));
    const double inflate = trial % 5 == 0 ? 0.0 : rng.Uniform(0.05, 0.6);
    const double cell = trial % 4 == 0 ? 0.2 : rng.Uniform(0.05, 0.5);
    const OccupancyGrid grid(s, 1.8, inflate, cell);
    int blocked = 0, mismatches = 0;
    for (int iy = 0; iy < grid.ny(); ++iy)
      for (int ix = 0; ix < grid.nx(); ++ix) {
        // The oracle: the distance to every obstacle and the boundary, at every cell.
        const bool want = StaticDistance2D(s, grid.CenterOf(ix, iy), 1.8) <= inflate;
        blocked += want;
        mismatches += want != grid.Blocked(ix, iy);
      }
    INFO("trial " << trial << ": " << grid.nx() << " x " << grid.ny() << " cells, " << blocked << " blocked");
    CHECK(mismatches == 0);
  }
}

TEST_CASE("FreeSpace::Connected agrees with whether A* finds a path", "[env][planning][astar]") {
  Rng rng(2122);
  int connected = 0, separated = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Scenario s = RandomScene(rng, 4 + static_cast<int>(rng.UniformInt(20)));
    const OccupancyGrid grid(s, 1.8, 0.3);
    const FreeSpace free_space(grid);
    for (int q = 0; q < 40; ++q) {
      const Eigen::Vector2d a(rng.Uniform(s.bounds_min.x(), s.bounds_max.x()), rng.Uniform(s.bounds_min.y(), s.bounds_max.y()));
      const Eigen::Vector2d b(rng.Uniform(s.bounds_min.x(), s.bounds_max.x()), rng.Uniform(s.bounds_min.y(), s.bounds_max.y()));
      const bool path = grid.ShortestPath(a, b).has_value();
      INFO("trial " << trial << " query " << q);
      CHECK(free_space.Connected(a, b) == path);
      connected += path;
      separated += !path && !grid.BlockedAt(a) && !grid.BlockedAt(b);
    }
  }
  // Both answers occur between free cells, so the test tells them apart.
  CHECK(connected > 50);
  CHECK(separated > 10);
}
