// Geometry of one horizontal LiDAR scan (S4: ray i at 2 pi i / num_rays, a ray without a return
// reads the range): how far a body can fly along a direction, whether a point is in line of
// sight, the openings of the scan and the passage readings. Pure functions; the intervention's
// release and escape (intervention/) and the observation's passage sectors read the scan
// through them (docs/intervention.md, "Scan geometry").
#pragma once

#include <Eigen/Core>
#include <limits>
#include <vector>

namespace coopnav {

// The corridor a direction's clearance is measured in.
struct BodyCorridor {
  double half_width = 0.5;          // m, UAV radius + margin
  // m, the corridor for hits beside the UAV (<= 0 or >= half_width: half_width for every hit).
  // A hit counts only if flying past it brings the UAV more than half_width - contact_half_width
  // closer than it is now, or within contact_half_width of it.
  double contact_half_width = 0.0;
};

// How far (m) a body can fly along `angle` before the first return inside its corridor: the
// minimum of r cos(delta) over rays within 90 degrees of `angle` whose hit lies less than the
// corridor's width to the side (the contact rule above). A ray reading `no_return` or more (the
// LiDAR range, when given) adds no_return itself, so a free corridor reads exactly the range.
// 0 when no ray lies within 90 degrees.
double DirectionalClearance(const float* ranges, int num_rays, double angle, double half_width,
                            double contact_half_width,
                            double no_return = std::numeric_limits<double>::infinity());
double DirectionalClearance(const float* ranges, int num_rays, double angle, const BodyCorridor& corridor,
                            double no_return = std::numeric_limits<double>::infinity());

// Whether the horizontal offset `to` is in line of sight: the corridor towards it is free up to
// min(|to|, lidar_range). With `beyond_range`, a ray without a return is free to the full range
// (so a point farther than the range can be in sight; without it, never).
bool InLineOfSight(const float* ranges, int num_rays, double lidar_range, const Eigen::Vector2d& to,
                   const BodyCorridor& corridor, bool beyond_range);

// The openings of a scan: for each maximal run of rays reading `depth` or more, bounded on both
// sides by returns nearer than depth, the direction (in [0, 2 pi)) of the middle of the chord
// between those two returns, when the chord is at least min_width long (a run wider than half a
// turn: the middle of the run). No ray nearer than depth = open all round = no openings. Fills
// `angles` (cleared first; its capacity is reused).
void OpeningDirections(const float* ranges, int num_rays, double depth, double min_width, std::vector<double>* angles);

// Passage readings (ObsConfig::passage_half_width): for each 45-degree sector k of S4, the
// longest free length of a body corridor of half width `half_width` over kPassageDirections
// directions spread evenly inside the sector, divided by lidar_range (in [0, 1]). `out` holds
// kNumSectors values; `points` is scratch (the returns as points).
inline constexpr int kPassageDirections = 15;  // 3 degrees apart
void PassageSectors(const float* ranges, int num_rays, double lidar_range, double half_width, float* out,
                    std::vector<Eigen::Vector2d>* points);

}  // namespace coopnav
