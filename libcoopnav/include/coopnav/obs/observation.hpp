// The observation builder (S6): one agent's 33-dim observation from its state, the K-step
// sliding window the actor sees, MAPPO's 21-dim view and the centralised critic's global state.
// An observation row is as wide as its layout (ObservationLayout): the paper's 33 entries first.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "coopnav/obs/guided_blocks.hpp"
#include "coopnav/obs/layout.hpp"
#include "coopnav/obs/memory.hpp"
#include "coopnav/obs/omega.hpp"

namespace coopnav {

// The guided observation (ours, beyond S6; docs/task.md, "Guided observation"): blocks appended
// after index 32, each present section one block, in this order.
// "guide" (kPathGuideWidth): the look-ahead point and remaining length of the cheapest path to the
// goal on the UAV's own sensed map (task/path_guide.hpp), the planner follower's planner with
// these three settings.
struct GuideObsConfig {
  double cell = 0.25;      // m, edge of a sensed-map cell
  double lookahead = 2.0;  // m, how far along the path the look-ahead point lies (the block's scale)
  int every = 5;           // steps between replans
};
// "scan" (sectors entries): the horizontal scan min-pooled into finer sectors (FineLidarProfile).
struct ScanObsConfig {
  int sectors = kDefaultFineSectors;
};
// "teammates" (7 count entries): the nearest teammates' relative position and velocity (NearestTeammates).
struct TeammatesObsConfig {
  int count = 1;
};

struct ObsConfig {
  double theta = kDefaultOcclusionThreshold;  // normalised occlusion threshold of omega and kappa
  int history = 16;                           // K, observations in the actor's window (S6)
  // Index 2, (goal_z - z): false = divided by d_max as S6 says; true = divided by the height of
  // the flight volume instead. A deviation from S6 (off by default): with d_max (28 m on
  // maze_01) one metre of altitude error reads 0.035, and learned teams drift into the floor
  // and ceiling (notebook/notebook.md).
  bool goal_z_by_height = false;
  // Indices 6-21 (LiDAR sectors and their frame delta): 0 = the reading d / R of S4 (R = LiDAR
  // range); r0 > 0 (m) = log(1 + d / r0) / log(1 + R / r0) instead, still 0 at d = 0 and 1 for
  // no hit. A deviation from S6 (off by default): with d / R, body contact (0.3 m) to 0.8 m spans
  // 0.04 of the input (0.15 with r0 = 0.5 m), and learned teams graze walls at full speed
  // (notebook/notebook.md). omega and kappa keep using d / R.
  double lidar_log_r0 = 0.0;
  // Indices 6-21 as passage readings (ours; 0 = off, the nearest return per sector of S6): > 0 (m)
  // = for each sector the longest free length of a body corridor of this half width over
  // directions inside it (PassageSectors), so a door narrower than a sector's arc shows as the
  // way it is, not as its frame. omega and kappa keep the nearest returns.
  double passage_half_width = 0.0;
  MemoryConfig memory;
  // The guided observation's blocks; absent = off (the paper's 33 entries).
  std::optional<GuideObsConfig> guide;
  std::optional<ScanObsConfig> scan;
  std::optional<TeammatesObsConfig> teammates;
};

// The layout `config` produces: the paper's blocks (ObsLayout::Paper()), then "guide", "scan" and
// "teammates" when their sections are present.
ObsLayout ObservationLayout(const ObsConfig& config);

// Per-agent observation matrices are row-major so that row i is agent i's contiguous vector and
// the whole (N, d_obs) block is the global state s = [o_1 || ... || o_N] in memory order. d_obs is
// the layout's dim() (33 for the paper's).
using ObsMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The normalisation scales of S6.
struct ObsScales {
  double d_max = 1.0;     // m, diagonal of the scenario bounds
  double v_max_xy = 2.0;  // m/s
  double v_max_z = 1.0;   // m/s
  double d_z = 0.0;       // m, divides the goal vector's z (index 2); <= 0: d_max (S6)
  double lidar_log = 0.0; // R / r0 of ObsConfig::lidar_log_r0; <= 0: indices 6-21 use d / R (S6)
};

// The LiDAR encoding of indices 6-13: `reading` (d / R) itself when log_scale <= 0, else
// log(1 + log_scale * reading) / log(1 + log_scale).
SectorReadings EncodeLidar(const SectorReadings& reading, double log_scale);

// Everything one agent's observation is made of.
struct AgentObsInput {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();     // m
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();     // m/s
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();         // m
  SectorReadings sectors = SectorReadings::Ones();        // current LiDAR sectors
  SectorReadings prev_sectors = SectorReadings::Ones();   // last step's; = sectors at reset
  // Indices 6-21 encode these instead of sectors / prev_sectors when set (passage readings,
  // ObsConfig::passage_half_width); omega always reads `sectors`, the nearest returns.
  const SectorReadings* lidar = nullptr;
  const SectorReadings* prev_lidar = nullptr;
  Eigen::Vector3d prev_action = Eigen::Vector3d::Zero();  // last executed action; 0 at reset
  MemoryFeatures memory = MemoryFeatures::Zero();         // VisitMemory::Features
};

Observation BuildObservation(const AgentObsInput& input, const ObsScales& scales, double theta);

// MAPPO's view: indices 0-13 and 22-28.
MappoObservation MappoView(const Observation& obs);

// The centralised critic's state s_t = [o_1 || ... || o_N] (N * d_obs) and its input with the
// joint action appended (N * d_obs + N * 3), the layout the critic MLP of S9 expects.
Eigen::VectorXf GlobalState(const ObsMatrix& obs);
Eigen::VectorXf CriticInput(const ObsMatrix& obs, const Eigen::MatrixX3d& joint_action);

// The last K observations of one agent. Reset fills the window with copies of the first
// observation (S6), so the actor never sees zeros that no state produces.
class ObservationWindow {
 public:
  // `width`: d_obs, entries of one observation.
  explicit ObservationWindow(int length = 16, int width = kObsDim);
  int length() const { return length_; }
  int width() const { return width_; }
  // `first` and `obs`: (width) entries; throws on another size.
  void Reset(const Eigen::Ref<const Eigen::VectorXf>& first);
  void Push(const Eigen::Ref<const Eigen::VectorXf>& obs);
  // (K, width), oldest first; row K-1 is the newest.
  void Ordered(ObsMatrix* out) const;
  Eigen::Map<const Eigen::VectorXf> newest() const;

 private:
  int length_;
  int width_;
  int head_ = 0;  // index of the oldest entry
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> ring_;  // (K, width), row per entry
};

// What a policy sees each step.
struct MultiAgentObs {
  ObsMatrix current;             // (N, d_obs) newest observation per agent
  std::vector<ObsMatrix> history;  // (N) each (K, d_obs), oldest first, last row = current
  int num_agents() const { return static_cast<int>(current.rows()); }
};

}  // namespace coopnav
