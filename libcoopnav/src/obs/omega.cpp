#include "coopnav/obs/omega.hpp"

#include <algorithm>
#include <cmath>

namespace coopnav {
namespace {

constexpr double kTwoPi = 6.283185307179586476925;
constexpr int kHalfSectors = kNumSectors / 2;  // sectors 0-3 are "left" (+y), 4-7 "right"

double Clip01(double x) { return std::clamp(x, 0.0, 1.0); }

}  // namespace

SectorOcclusion ClassifySectors(const SectorReadings& sectors, double theta) {
  SectorOcclusion occ;
  for (int k = 0; k < kNumSectors; ++k) {
    occ.blocked[k] = sectors[k] < theta;
    occ.num_blocked += occ.blocked[k] ? 1 : 0;
  }
  if (occ.num_blocked == 0) {
    occ.longest_clear_run = kNumSectors;
  } else {
    // Circular run: start just after a blocked sector so no run wraps past the start.
    int start = 0;
    while (!occ.blocked[start]) ++start;
    int best = 0, run = 0;
    for (int j = 1; j <= kNumSectors; ++j) {
      const int k = (start + j) % kNumSectors;
      run = occ.blocked[k] ? 0 : run + 1;
      best = std::max(best, run);
    }
    occ.longest_clear_run = best;
  }
  int left = 0, right = 0;
  for (int k = 0; k < kHalfSectors; ++k) {
    left += occ.blocked[k] ? 1 : 0;
    right += occ.blocked[k + kHalfSectors] ? 1 : 0;
  }
  occ.mean_left = static_cast<double>(left) / kHalfSectors;
  occ.mean_right = static_cast<double>(right) / kHalfSectors;
  return occ;
}

Omega ComputeOmega(const SectorOcclusion& occ) {
  // Paper eq. (omega components); the constants 5, 3, 2 are the equation's own.
  const double n = occ.num_blocked;
  const double g = occ.longest_clear_run;
  Omega omega;
  omega[kOmegaDead] = Clip01((n - 5.0) / 3.0) * Clip01(1.0 - (g - 1.0) / 2.0);
  omega[kOmegaWall] = std::abs(occ.mean_left - occ.mean_right);
  omega[kOmegaNarrow] = Clip01((std::min(g, 3.0) - 1.0) / 2.0) * Clip01(n / 5.0);
  omega[kOmegaOpen] = (kNumSectors - n) / kNumSectors;
  return omega;
}

Omega ComputeOmega(const SectorReadings& sectors, double theta) { return ComputeOmega(ClassifySectors(sectors, theta)); }

int SectorOfDirection(double dx, double dy) {
  double angle = std::atan2(dy, dx);
  if (angle < 0.0) angle += kTwoPi;
  const int k = static_cast<int>(std::floor(angle / (kTwoPi / kNumSectors)));
  return std::clamp(k, 0, kNumSectors - 1);  // angle == 2*pi after rounding lands in the last
}

}  // namespace coopnav
