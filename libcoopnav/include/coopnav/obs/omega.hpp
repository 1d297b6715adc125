// The structure parameter omega (paper Section "Structure-aware Generalisation Mechanism",
// eq. (omega components)) and the sector geometry it shares with the reward's corridor term.
// Pure functions of the 8 normalised LiDAR sector readings.
#pragma once

#include <array>

#include "coopnav/obs/layout.hpp"

namespace coopnav {

// Default occlusion threshold theta on a normalised reading: 0.25 of 12 m = 3 m (S6).
inline constexpr double kDefaultOcclusionThreshold = 0.25;

// Which sectors are blocked and the derived counts of the omega equation.
struct SectorOcclusion {
  std::array<bool, kNumSectors> blocked{};  // b_k = reading_k < theta
  int num_blocked = 0;                      // n_block = sum_k b_k
  int longest_clear_run = kNumSectors;      // g, counted circularly; kNumSectors if none blocked
  double mean_left = 0.0;                   // b_left = mean of b_0..b_3 (+y side)
  double mean_right = 0.0;                  // b_right = mean of b_4..b_7
};

SectorOcclusion ClassifySectors(const SectorReadings& sectors, double theta = kDefaultOcclusionThreshold);

// omega = (dead, wall, narrow, open), paper eq. (omega components):
//   dead   = clip((n_block - 5)/3, 0, 1) * clip(1 - (g - 1)/2, 0, 1)
//   wall   = |b_left - b_right|
//   narrow = clip((min(g, 3) - 1)/2, 0, 1) * clip(n_block/5, 0, 1)
//   open   = (8 - n_block)/8
Omega ComputeOmega(const SectorOcclusion& occlusion);
Omega ComputeOmega(const SectorReadings& sectors, double theta = kDefaultOcclusionThreshold);

// The sector holding the horizontal direction (dx, dy): sector k covers [45k, 45(k+1)) degrees
// from +x, counter-clockwise (S4). (0, 0) maps to sector 0.
int SectorOfDirection(double dx, double dy);

}  // namespace coopnav
