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
// The oracle: the box at 200001 phases along its segment.
double SampledSweptDistance(const MovingObstacle& m, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= 200000; ++i) {
    const double t = i / 200000.0;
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
  for (int trial = 0; trial < 300; ++trial) {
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
    // nearest phase is within one sample step, so at most |to - from| / 200000 above it.
    CHECK(exact <= sampled + 1e-12);
    CHECK(exact >= sampled - (m.to - m.from).norm() / 200000.0 - 1e-12);
  }
}
