// A UAV's own map of its flight level, built from its LiDAR returns (ours, beyond the paper):
// an occupancy grid over the arena's horizontal bounds that remembers every return seen, and
// forgets the ones a later scan sees through. It knows only its bounds and its cell; the planned
// escape (planned_escape.hpp) plans on it. docs/intervention.md, "Sensed map".
//
//   SensedMap map(bounds_min, bounds_max, cell);
//   map.Integrate(position, ranges, num_rays, lidar_range);  // after every scan (+ teammates to leave out)
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace coopnav {

class SensedMap {
 public:
  // Cells of `cell` > 0 metres cover the horizontal bounds.
  SensedMap(const Eigen::Vector2d& bounds_min, const Eigen::Vector2d& bounds_max, double cell);

  // Forgets every return (the episode's start).
  void Reset();
  // Marks the cells holding the scan's returns occupied, and those between the returns of
  // neighbouring rays that lie closer together than 0.15 times their range (one surface, seen
  // at a grazing angle). Ray i points at 2 pi i / num_rays (S4); a ray reading lidar_range or
  // more has no return. Returns within skip_radius of one of `skip` (teammates) are left out,
  // and no surface is joined across them. Allocates nothing once the list of occupied cells has
  // reached its episode's size.
  void Integrate(const Eigen::Vector2d& position, const float* ranges, int num_rays, double lidar_range,
                 const std::vector<Eigen::Vector2d>& skip = {}, double skip_radius = 0.0);
  // Clears the occupied cells this scan sees through (a moving obstacle that has gone, a
  // spurious return); cells with a return in the last integrated scan stay.
  void ClearSeenThrough(const Eigen::Vector2d& position, const float* ranges, int num_rays, double lidar_range);

  bool Occupied(const Eigen::Vector2d& p) const;
  bool occupied_cell(int index) const { return occupied_cell_[index] != 0; }
  const std::vector<int>& occupied() const { return occupied_; }  // indices of the occupied cells
  int num_occupied() const { return static_cast<int>(occupied_.size()); }

  int IndexOf(const Eigen::Vector2d& p) const;  // -1 outside the grid
  Eigen::Vector2d CenterOf(int index) const;
  double cell() const { return cell_; }
  int nx() const { return nx_; }
  int ny() const { return ny_; }

 private:
  void Mark(const Eigen::Vector2d& p);  // the cell of a return (or between two) occupied
  void Rays(int num_rays);

  Eigen::Vector2d origin_;
  double cell_;
  int nx_, ny_;
  std::vector<char> occupied_cell_;      // (nx * ny) 1 = a return seen in it and not seen through since
  std::vector<std::uint32_t> hit_scan_;  // (nx * ny) the last scan with a return in it
  std::vector<int> occupied_;            // indices of the occupied cells
  std::vector<Eigen::Vector2d> ray_directions_;
  std::uint32_t scan_ = 0;               // scans integrated this episode
};

}  // namespace coopnav
