// Execution-level safety filter: a discrete-time control barrier function (CBF) on the velocity
// command each UAV is about to execute. It runs last in the action chain (policy -> escape
// override -> filter), is off by default, and is not part of the paper (docs/task.md, "Safety
// filter").
//
// For each constraint with clearance h >= 0 the filter keeps h(k+1) >= (1 - gamma) h(k), i.e.
//   closing speed of the *realised* velocity * dt  <=  gamma * h.
// The realised velocity of S2's first-order lag is v' = a v + (1 - a) v_cmd, a = exp(-dt / tau_v),
// and the UAV moves v' dt along a straight line, so every constraint is linear in the normalised
// command u in [-1, 1]^3:  g^T u <= b.  Constraints:
// - LiDAR: each local minimum of the range profile (per continuous stretch of the scan) is a
//   return p; its half-space e^T (p - x') >= r + margin (e the ray direction) keeps the UAV
//   sphere off p, and at a local minimum of a flat or convex surface it is that surface's tangent
//   plane. A return whose surface approaches (a moving obstacle) at w m/s adds w to the closing
//   speed and w * dt to the margin: obstacles move before the UAVs within a step (S2), so the box
//   must not touch the UAV at its *next* pre-move either. w comes from the scan itself by default
//   (how far the previous scan, seen from the previous sensor position, reached towards the same
//   point), or from the simulator's state as an upper bound (`moving = "truth"`).
// - Floor and ceiling: the same on the vertical axis.
// - Other UAVs: the pairwise barrier |x_i - x_j| - 2r - margin, linearised along the line of
//   centres; each UAV takes half of it (multi-robot safety barrier certificates), all of it when
//   the other one has arrived and hovers.
// The vertical component is solved first, as an interval from floor and ceiling narrowed so that
// the full horizontal command away from each other UAV still meets its barrier (two UAVs on a
// vertical line have no horizontal lever), then the horizontal QP
//   min ||u - u_nom||^2  s.t.  G u <= b,  u in [-1, 1]^2
// exactly, as the nearest feasible candidate among u_nom, its projections onto each constraint
// line and the vertices of each pair (the optimum lies on at most two active constraints in 2-D).
// When no command satisfies every constraint, the filter takes the candidate with the smallest
// worst violation (the safest brake).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "coopnav/env/world.hpp"

namespace coopnav {

enum class MovingEstimate : int {
  kOff = 0,    // every return is static
  kScan = 1,   // approach speed from two consecutive scans (what the UAV senses; the default)
  kTruth = 2,  // approach speed from the simulator's moving-obstacle state (upper bound, diagnostics)
};
const char* ToString(MovingEstimate m);

// Which action the replay buffer and the demo buffers store when the filter is on.
enum class ReplayAction : int {
  kProposed = 0,  // what the policy (or the override while it flies) proposed, before the filter
  kExecuted = 1,  // what the filter let through
};
const char* ToString(ReplayAction a);

struct SafetyConfig {
  bool enabled = false;            // safety.enabled; off = the paper's system
  double gamma = 0.3;              // CBF rate in (0, 1]: the share of the clearance a step may use
  double margin = 0.05;            // m beyond the UAV radius (corners between rays, lag rounding)
  // A ray is a constraint if it is the nearest return within +-neighbourhood rays of its
  // continuous stretch; neighbouring rays farther apart in range than `jump` start a new stretch
  // (an occluding edge), so the partly hidden surface behind it keeps a constraint of its own.
  int neighbourhood = 2;           // rays
  double jump = 0.25;              // m
  bool agents = true;              // pairwise barriers with the other UAVs
  bool vertical = true;            // floor and ceiling
  MovingEstimate moving = MovingEstimate::kScan;
  double max_obstacle_speed = 2.0;  // m/s, cap of an estimated approach speed
  double min_obstacle_speed = 0.5;  // m/s, slower estimated approach is scan noise (static)
  ReplayAction replay_action = ReplayAction::kProposed;
};

// What the filter did to one agent's command at one step.
struct SafetyOutcome {
  bool corrected = false;   // the command changed
  bool feasible = true;     // false: no command met every constraint (safest brake taken)
  double correction = 0.0;  // ||u_filtered - u_nominal|| in normalised action units
  int constraints = 0;      // constraints built (LiDAR, vertical, agents)
};

class SafetyFilter {
 public:
  SafetyFilter(const SafetyConfig& config, const SimConfig& sim);

  const SafetyConfig& config() const { return config_; }

  // Starts an episode: the previous scan of every agent is its reset scan.
  void Reset(const WorldState& state);

  // Filters `commands` (N, 3), already clipped to [-1, 1], for the step `model` will take from
  // `state`, in place; arrived agents are left alone. `outcomes` gets one entry per agent. Then
  // keeps `state`'s scans as the previous frame of the next call.
  void Apply(const WorldModel& model, const WorldState& state, Eigen::MatrixX3d* commands,
             std::vector<SafetyOutcome>* outcomes);

  // The horizontal constraints of agent `i` of the last Apply as rows (g_x, g_y, b) of g^T u <= b
  // (tests and diagnostics).
  const std::vector<Eigen::Vector3d>& constraints(int i) const { return rows_[static_cast<std::size_t>(i)]; }

 private:
  void Observe(const WorldState& state);
  void BuildLidarRows(const WorldModel& model, const WorldState& state, int i, double a, double b);
  double ApproachSpeed(const WorldModel& model, const WorldState& state, int i, int ray, const Eigen::Vector2d& hit) const;

  SafetyConfig config_;
  SimConfig sim_;
  std::vector<std::vector<Eigen::Vector3d>> rows_;  // (N) horizontal rows (g_x, g_y, b)
  RowMatrixXf prev_ranges_;                          // (N, num_rays) metres, previous scan
  std::vector<Eigen::Vector3d> prev_sensor_;         // (N) sensor position of the previous scan
  std::vector<Eigen::Vector2d> ray_dir_;             // (num_rays) unit ray directions
};

// The exact solution of min ||u - u_nom||^2 s.t. rows (g, b): g^T u <= b, |u_k| <= 1 in 2-D,
// or, when infeasible, the candidate with the smallest worst normalised violation. Returns
// whether the constraints were feasible.
bool SolveSafetyQp(const std::vector<Eigen::Vector3d>& rows, const Eigen::Vector2d& u_nom, Eigen::Vector2d* u);

}  // namespace coopnav
