#include "env/collision_world.hpp"

#include <fcl/fcl.h>

#include <cmath>

#include "env/geometry2d.hpp"

namespace coopnav {
namespace {

using fcl::CollisionGeometryd;
using fcl::CollisionObjectd;

fcl::Transform3d Translation(const Eigen::Vector3d& p) {
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = p;
  return tf;
}

fcl::Transform3d BoxPose(const BoxObstacle& b) {
  fcl::Transform3d tf = Translation(b.center);
  tf.linear() = Eigen::AngleAxisd(b.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return tf;
}

// FCL appends a contact to its result on every hit, which allocates the first time; one result
// per thread, cleared before each use, keeps the queries allocation-free in steady state.
fcl::CollisionResultd& ScratchResult() {
  thread_local fcl::CollisionResultd result;
  result.clear();
  return result;
}

// Typed adaptors over FCL's void* callbacks.
struct AnyHit {
  fcl::CollisionRequestd request;
  bool hit = false;
};

bool AnyHitCallback(CollisionObjectd* a, CollisionObjectd* b, void* data) {
  auto* query = static_cast<AnyHit*>(data);
  if (query->hit) return true;
  if (fcl::collide(a, b, query->request, ScratchResult()) > 0) query->hit = true;
  return query->hit;  // true stops the traversal
}

struct MinDistance {
  fcl::DistanceRequestd request;
  double distance = std::numeric_limits<double>::infinity();
};

bool MinDistanceCallback(CollisionObjectd* a, CollisionObjectd* b, void* data, double& best) {
  auto* query = static_cast<MinDistance*>(data);
  fcl::DistanceResultd result;
  fcl::distance(a, b, query->request, result);
  query->distance = std::min(query->distance, result.min_distance);
  best = query->distance;
  return query->distance <= 0.0;
}

}  // namespace

struct CollisionWorld::Impl {
  std::vector<std::shared_ptr<CollisionGeometryd>> geometries;
  std::vector<std::unique_ptr<CollisionObjectd>> objects;
  fcl::DynamicAABBTreeCollisionManagerd manager;
  std::shared_ptr<fcl::Sphered> uav;
  std::vector<std::shared_ptr<fcl::Boxd>> moving;

  void AddStatic(std::shared_ptr<CollisionGeometryd> g, const fcl::Transform3d& tf) {
    auto obj = std::make_unique<CollisionObjectd>(g, tf);
    obj->computeAABB();
    geometries.push_back(std::move(g));
    objects.push_back(std::move(obj));
  }
};

CollisionWorld::CollisionWorld(const Scenario& scenario, double uav_radius,
                               const std::vector<Eigen::Vector3d>& moving_sizes)
    : impl_(std::make_unique<Impl>()), radius_(uav_radius) {
  for (const auto& b : scenario.boxes) {
    impl_->AddStatic(std::make_shared<fcl::Boxd>(b.size), BoxPose(b));
  }
  for (const auto& c : scenario.cylinders) {
    const detail::Circle2 circle = detail::CircleOf(c, scenario);
    const double h = circle.z_hi - circle.z_lo;
    impl_->AddStatic(std::make_shared<fcl::Cylinderd>(c.radius, h),
                     Translation({c.center.x(), c.center.y(), circle.z_lo + 0.5 * h}));
  }
  for (const auto& w : detail::BoundaryWalls(scenario)) impl_->AddStatic(std::make_shared<fcl::Boxd>(w.size), BoxPose(w));
  // Floor and ceiling as slabs just outside the flight volume.
  const Eigen::Vector3d lo = scenario.bounds_min, hi = scenario.bounds_max, ext = hi - lo;
  const double t = 1.0;
  const Eigen::Vector3d slab(ext.x() + 2 * t, ext.y() + 2 * t, t);
  const Eigen::Vector2d mid = 0.5 * (lo + hi).head<2>();
  impl_->AddStatic(std::make_shared<fcl::Boxd>(slab), Translation({mid.x(), mid.y(), lo.z() - 0.5 * t}));
  impl_->AddStatic(std::make_shared<fcl::Boxd>(slab), Translation({mid.x(), mid.y(), hi.z() + 0.5 * t}));

  std::vector<CollisionObjectd*> raw;
  for (auto& o : impl_->objects) raw.push_back(o.get());
  impl_->manager.registerObjects(raw);
  impl_->manager.setup();

  impl_->uav = std::make_shared<fcl::Sphered>(uav_radius);
  for (const auto& size : moving_sizes) {
    impl_->moving.push_back(std::make_shared<fcl::Boxd>(size));
    moving_bound_.push_back(0.5 * size.norm());
  }
}

CollisionWorld::~CollisionWorld() = default;

bool CollisionWorld::SphereHitsStatic(const Eigen::Vector3d& p) const {
  CollisionObjectd query(impl_->uav, Translation(p));
  AnyHit data;
  impl_->manager.collide(&query, &data, AnyHitCallback);
  return data.hit;
}

double CollisionWorld::StaticDistance(const Eigen::Vector3d& p) const {
  CollisionObjectd query(impl_->uav, Translation(p));
  MinDistance data;
  impl_->manager.distance(&query, &data, MinDistanceCallback);
  return data.distance;
}

bool CollisionWorld::SphereHitsMoving(const Eigen::Vector3d& p, int m, const Eigen::Vector3d& c,
                                      ContactInfo* contact) const {
  // Bounding-sphere cull before the narrow phase.
  if ((p - c).norm() > radius_ + moving_bound_[m]) return false;
  fcl::CollisionRequestd request;
  request.enable_contact = contact != nullptr;
  request.num_max_contacts = 1;
  fcl::CollisionResultd& result = ScratchResult();
  fcl::collide(impl_->uav.get(), Translation(p), impl_->moving[m].get(), Translation(c), request, result);
  if (!result.isCollision()) return false;
  if (contact) {
    // Push-out direction: from the box towards the sphere centre, along the closest-point
    // direction of the box (robust even when FCL's contact normal is degenerate).
    const Eigen::Vector3d half = 0.5 * impl_->moving[m]->side;
    const Eigen::Vector3d local = p - c;
    const Eigen::Vector3d closest = local.cwiseMax(-half).cwiseMin(half);
    Eigen::Vector3d n = local - closest;
    double depth;
    if (n.norm() > 1e-9) {
      depth = radius_ - n.norm();
      n.normalize();
    } else {
      // Centre inside the box: leave through the nearest face.
      const Eigen::Vector3d gap = half - local.cwiseAbs();
      int axis;
      gap.minCoeff(&axis);
      n = Eigen::Vector3d::Zero();
      n[axis] = local[axis] >= 0 ? 1.0 : -1.0;
      depth = gap[axis] + radius_;
    }
    contact->normal = n;
    contact->depth = std::max(depth, 0.0);
  }
  return true;
}

bool CollisionWorld::SpheresTouch(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  if ((a - b).squaredNorm() > 4.0 * radius_ * radius_ * 1.0001) return false;
  fcl::CollisionRequestd request;
  return fcl::collide(impl_->uav.get(), Translation(a), impl_->uav.get(), Translation(b), request, ScratchResult()) > 0;
}

}  // namespace coopnav
