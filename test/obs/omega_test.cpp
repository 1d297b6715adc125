#include <catch2/catch.hpp>

#include "coopnav/obs/omega.hpp"

using namespace coopnav;

namespace {

// Readings from a blocked pattern: blocked sectors read 0.1 (1.2 m), clear ones 1.0.
SectorReadings FromBlocked(const std::array<int, kNumSectors>& blocked) {
  SectorReadings s;
  for (int k = 0; k < kNumSectors; ++k) s[k] = blocked[k] ? 0.1f : 1.0f;
  return s;
}

void CheckOmega(const Omega& w, double dead, double wall, double narrow, double open) {
  CHECK(w[kOmegaDead] == Approx(dead));
  CHECK(w[kOmegaWall] == Approx(wall));
  CHECK(w[kOmegaNarrow] == Approx(narrow));
  CHECK(w[kOmegaOpen] == Approx(open));
}

}  // namespace

TEST_CASE("ComputeOmega: open area has no blocked sector", "[obs][omega]") {
  const SectorOcclusion occ = ClassifySectors(SectorReadings::Ones());
  CHECK(occ.num_blocked == 0);
  CHECK(occ.longest_clear_run == 8);
  CheckOmega(ComputeOmega(SectorReadings::Ones()), 0.0, 0.0, 0.0, 1.0);
}

TEST_CASE("ComputeOmega: dead end with 7 blocked sectors", "[obs][omega]") {
  // Only sector 3 clear: n = 7, g = 1 -> dead = (2/3) * 1; left 3/4 vs right 4/4.
  const auto s = FromBlocked({1, 1, 1, 0, 1, 1, 1, 1});
  const SectorOcclusion occ = ClassifySectors(s);
  CHECK(occ.num_blocked == 7);
  CHECK(occ.longest_clear_run == 1);
  CheckOmega(ComputeOmega(s), 2.0 / 3.0, 0.25, 0.0, 1.0 / 8.0);
}

TEST_CASE("ComputeOmega: fully enclosed saturates the dead-end clips", "[obs][omega]") {
  // n = 8 -> first clip 1; g = 0 -> 1 - (0 - 1)/2 = 1.5 clipped to 1.
  CheckOmega(ComputeOmega(FromBlocked({1, 1, 1, 1, 1, 1, 1, 1})), 1.0, 0.0, 0.0, 0.0);
}

TEST_CASE("ComputeOmega: single wall on the left side", "[obs][omega]") {
  // Sectors 0-3 (+y) blocked: wall = |1 - 0| = 1; g = 4 -> narrow = 1 * 4/5.
  CheckOmega(ComputeOmega(FromBlocked({1, 1, 1, 1, 0, 0, 0, 0})), 0.0, 1.0, 0.8, 0.5);
  // The mirror image on the right.
  CheckOmega(ComputeOmega(FromBlocked({0, 0, 0, 0, 1, 1, 1, 1})), 0.0, 1.0, 0.8, 0.5);
}

TEST_CASE("ComputeOmega: narrow entrance with 2 consecutive clear sectors", "[obs][omega]") {
  // Sectors 0, 1 clear: n = 6, g = 2 -> dead = (1/3)(1/2), narrow = (1/2) * 1.
  CheckOmega(ComputeOmega(FromBlocked({0, 0, 1, 1, 1, 1, 1, 1})), 1.0 / 6.0, 0.5, 0.5, 0.25);
}

TEST_CASE("ComputeOmega: narrow entrance with 3 clear sectors wrapping past sector 0", "[obs][omega]") {
  // Sectors 7, 0, 1 clear: the run is counted circularly, g = 3; n = 5 -> dead clip at 0.
  const auto s = FromBlocked({0, 0, 1, 1, 1, 1, 1, 0});
  CHECK(ClassifySectors(s).longest_clear_run == 3);
  CheckOmega(ComputeOmega(s), 0.0, 0.25, 1.0, 3.0 / 8.0);
}

TEST_CASE("ComputeOmega: clip boundaries", "[obs][omega]") {
  SECTION("n_block = 5 is the lower edge of the dead-end clip") {
    // Clear 0, 2, 4: g = 1, n = 5 -> dead = 0 * 1; narrow = 0 (g = 1).
    CheckOmega(ComputeOmega(FromBlocked({0, 1, 0, 1, 0, 1, 1, 1})), 0.0, 0.25, 0.0, 3.0 / 8.0);
  }
  SECTION("n_block = 6 with g = 1 gives dead = 1/3") {
    CheckOmega(ComputeOmega(FromBlocked({0, 1, 0, 1, 1, 1, 1, 1})), 1.0 / 3.0, 0.5, 0.0, 0.25);
  }
  SECTION("g = 3 is the lower edge of the dead-end gap clip and the top of the narrow clip") {
    // n = 5, g = 3 (see above); with g = 4 narrow stays 1 (min(g, 3)).
    const auto w = ComputeOmega(FromBlocked({0, 0, 0, 0, 1, 1, 1, 1}));
    CHECK(w[kOmegaNarrow] == Approx(0.8));  // limited by n_block / 5 = 0.8
  }
  SECTION("n_block >= 5 saturates the narrow occlusion clip") {
    const auto w5 = ComputeOmega(FromBlocked({0, 0, 0, 1, 1, 1, 1, 1}));  // n = 5, g = 3
    CHECK(w5[kOmegaNarrow] == Approx(1.0));
  }
  SECTION("a reading exactly at theta is not blocked") {
    SectorReadings s = SectorReadings::Ones();
    s[2] = 0.25f;
    CHECK(ClassifySectors(s, 0.25).num_blocked == 0);
    s[2] = 0.2499f;
    CHECK(ClassifySectors(s, 0.25).num_blocked == 1);
  }
}

TEST_CASE("ClassifySectors counts the longest clear run circularly", "[obs][omega]") {
  CHECK(ClassifySectors(FromBlocked({0, 0, 1, 1, 1, 1, 0, 0})).longest_clear_run == 4);
  CHECK(ClassifySectors(FromBlocked({1, 0, 0, 0, 0, 0, 0, 0})).longest_clear_run == 7);
  CHECK(ClassifySectors(FromBlocked({0, 1, 0, 1, 0, 1, 0, 1})).longest_clear_run == 1);
}

TEST_CASE("SectorOfDirection follows the S4 sector convention", "[obs][omega]") {
  CHECK(SectorOfDirection(1.0, 0.0) == 0);
  CHECK(SectorOfDirection(1.0, 1.0) == 1);  // 45 degrees starts sector 1
  CHECK(SectorOfDirection(0.0, 1.0) == 2);
  CHECK(SectorOfDirection(-1.0, 0.0) == 4);
  CHECK(SectorOfDirection(0.0, -1.0) == 6);
  CHECK(SectorOfDirection(1.0, -0.01) == 7);
}
