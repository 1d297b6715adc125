// The one place FCL is used. The static scene (obstacles, boundary walls, floor and ceiling)
// lives in a dynamic-AABB-tree broad-phase manager built once; moving obstacles and UAVs are
// tested with FCL's stateless narrow phase (geometry + transform), so no FCL object is ever
// moved and no AABB can go stale. All queries are const and allocation-free after construction.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "coopnav/env/scenario.hpp"

namespace coopnav {

struct ContactInfo {
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // unit, pointing from the obstacle into the UAV
  double depth = 0.0;                                 // metres of penetration
};

class CollisionWorld {
 public:
  CollisionWorld(const Scenario& scenario, double uav_radius, const std::vector<Eigen::Vector3d>& moving_sizes);
  ~CollisionWorld();

  // A UAV sphere at p against the static scene (broad phase + narrow phase).
  bool SphereHitsStatic(const Eigen::Vector3d& p) const;
  // Distance from the UAV sphere's surface at p to the nearest static object (<= 0 if touching).
  double StaticDistance(const Eigen::Vector3d& p) const;
  // A UAV sphere at p against moving box m centred at c; fills `contact` (if given) on a hit.
  bool SphereHitsMoving(const Eigen::Vector3d& p, int m, const Eigen::Vector3d& c, ContactInfo* contact) const;
  // Two UAV spheres.
  bool SpheresTouch(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;

  double uav_radius() const { return radius_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double radius_;
  std::vector<double> moving_bound_;  // (M) bounding-sphere radius of each moving box
};

}  // namespace coopnav
