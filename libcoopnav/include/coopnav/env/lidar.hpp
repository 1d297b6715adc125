// The LiDAR (S4): a single horizontal channel of num_rays rays, ray i at angle 2*pi*i/num_rays
// from +x, counter-clockwise. FCL has no ray query, so ray casting is our own: exact ray-box,
// ray-cylinder and ray-sphere tests. CastRays is the fast batched version (the scene is cut by
// the horizontal plane of the sensor into 2D shapes, and each shape is tested only against the
// rays inside the angular interval it subtends); CastRayBruteForce is the slow 3D oracle that
// tests one ray against every object, kept for the tests.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "coopnav/env/config.hpp"
#include "coopnav/env/scenario.hpp"

namespace coopnav {

// The moving parts of a scene at one instant.
struct DynamicScene {
  const std::vector<Eigen::Vector3d>* agent_positions = nullptr;  // (N) sphere centres
  double agent_radius = 0.3;                                       // m
  const std::vector<Eigen::Vector3d>* moving_centers = nullptr;   // (M) box centres
};

class RayCaster {
 public:
  RayCaster(const Scenario& scenario, const LidarConfig& config);

  const LidarConfig& config() const { return config_; }

  // Casts all rays of agent `self` (excluded from hits) from `sensor` (the LiDAR origin, i.e.
  // agent position + mount height). `ranges` must have config().num_rays entries; each gets the
  // nearest hit distance in metres, or config().range if nothing is hit within range.
  void CastRays(const Eigen::Vector3d& sensor, int self, const DynamicScene& scene, float* ranges) const;

  // One ray, direction (cos a, sin a, 0), against every object in 3D. Returns the hit distance
  // or `range` if none. The oracle for CastRays.
  double CastRayBruteForce(const Eigen::Vector3d& sensor, double angle, int self, const DynamicScene& scene) const;

  // Sector readings (S4): min range of each sector / range, in [0, 1].
  void Sectors(const float* ranges, float* sectors) const;

  // The ray index range [begin, end) of sector k.
  int SectorBegin(int k) const;

 private:
  struct Rect {  // a box's footprint with its vertical extent
    Eigen::Vector2d center, half;
    double c, s;          // cos/sin of yaw
    double z_lo, z_hi;
  };
  struct Circle {
    Eigen::Vector2d center;
    double radius, z_lo, z_hi;
  };
  void CastRect(const Eigen::Vector2d& o, const Rect& r, float* ranges) const;
  void CastCircle(const Eigen::Vector2d& o, const Eigen::Vector2d& c, double radius, float* ranges) const;

  LidarConfig config_;
  std::vector<Rect> rects_;      // static boxes, cylinders excluded, boundary walls included
  std::vector<Circle> circles_;  // static cylinders
  std::vector<Eigen::Vector3d> moving_sizes_;  // (M) full sizes of the moving boxes
  std::vector<double> cos_, sin_;              // (num_rays) ray directions
  std::vector<int> sector_begin_;              // (num_sectors + 1)
};

}  // namespace coopnav
