#include <catch2/catch.hpp>

#include "coopnav/obs/memory.hpp"

using namespace coopnav;

TEST_CASE("UniqueCellRatio is 1 for a straight flight and drops for back-and-forth", "[obs][memory]") {
  CHECK(UniqueCellRatio({}) == 1.0);
  CHECK(UniqueCellRatio({{0, 0}, {0, 0}, {1, 0}, {2, 0}, {2, 0}}) == 1.0);
  // Entries A B A B: 4 entries, 2 unique cells.
  CHECK(UniqueCellRatio({{0, 0}, {1, 0}, {1, 0}, {0, 0}, {1, 0}}) == Approx(0.5));
  // Hovering in one cell: 1 entry, 1 unique (hover is C_hover's business, not rho's).
  CHECK(UniqueCellRatio({{3, 3}, {3, 3}, {3, 3}}) == 1.0);
}

TEST_CASE("TrajectorySpan is the bounding-box diagonal", "[obs][memory]") {
  CHECK(TrajectorySpan({}) == 0.0);
  CHECK(TrajectorySpan({{0, 0}, {3, 0}, {1, 4}}) == Approx(5.0));
}

TEST_CASE("VisitMemory counts visits and computes the four features", "[obs][memory]") {
  MemoryConfig config;
  config.window = 3;
  config.span_scale = 4.0;
  VisitMemory mem({0.0, 0.0}, {20.0, 20.0}, config);
  mem.Reset({0.5, 0.5, 1.8});
  // First visit of a fresh cell: n = 0 -> 1/sqrt(1).
  CHECK(mem.current_previous_visits() == 0);
  MemoryFeatures f = mem.Features(false);
  CHECK(f[kMemNovelty] == Approx(1.0));
  CHECK(f[kMemUniqueRatio] == Approx(1.0));
  CHECK(f[kMemSpan] == Approx(0.0));
  CHECK(f[kMemIntervention] == 0.0f);

  mem.Visit({0.7, 0.2, 1.8});  // same cell again: n = 1
  CHECK(mem.Features(true)[kMemNovelty] == Approx(1.0 / std::sqrt(2.0)));
  CHECK(mem.Features(true)[kMemIntervention] == 1.0f);
  CHECK(mem.Count({0.1, 0.9}) == 2);

  // The window keeps the last 3 positions: x = 1.5, 2.5, 3.5 -> span 2 m -> 0.5.
  mem.Visit({1.5, 0.5, 1.8});
  mem.Visit({2.5, 0.5, 1.8});
  mem.Visit({3.5, 0.5, 1.8});
  CHECK(mem.window_full());
  CHECK(mem.Span() == Approx(2.0));
  CHECK(mem.Features(false)[kMemSpan] == Approx(0.5));
  // Span saturates at 1.
  mem.Visit({13.5, 0.5, 1.8});
  CHECK(mem.Features(false)[kMemSpan] == Approx(1.0));
  // Reset clears the counts.
  mem.Reset({10.5, 10.5, 1.8});
  CHECK(mem.Count({0.5, 0.5}) == 0);
  CHECK(mem.window_size() == 1);
}

TEST_CASE("VisitMemory grid edges", "[obs][memory]") {
  VisitMemory mem({-10.0, -5.0}, {10.0, 5.0}, MemoryConfig{});
  CHECK(mem.Contains({-9.99, -4.99}));
  CHECK_FALSE(mem.Contains({10.01, 0.0}));
  CHECK(mem.CellOf({-10.0, -5.0}) == Eigen::Vector2i(0, 0));
  CHECK(mem.CellOf({9.999, 4.999}) == Eigen::Vector2i(19, 9));
  CHECK(mem.CellOf({50.0, 50.0}) == Eigen::Vector2i(19, 9));  // clamped
}
