// The observation layout (SPEC S6, paper Table "Composition of the local observation vector").
// Every index range is named here; code elsewhere never spells a raw observation index.
//
//   index  size  content                                             range
//   0-2     3    (goal - position) / d_max                           [-1, 1]
//   3-5     3    velocity / (v_max_xy, v_max_xy, v_max_z)            [-1, 1]
//   6-13    8    LiDAR sectors, min range / range                    [0, 1]
//   14-21   8    LiDAR frame delta, previous - current               [-1, 1]
//   22-24   3    previous executed action                            [-1, 1]
//   25-28   4    visitation memory (novelty, rho, span, active)      [0, 1]
//   29-32   4    structure parameter omega (dead, wall, narrow, open) [0, 1]
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace coopnav {

inline constexpr int kNumSectors = 8;  // LiDAR sectors (S4); the observation layout depends on it

inline constexpr int kObsGoalBegin = 0;
inline constexpr int kObsGoalSize = 3;
inline constexpr int kObsVelocityBegin = kObsGoalBegin + kObsGoalSize;  // 3
inline constexpr int kObsVelocitySize = 3;
inline constexpr int kObsLidarBegin = kObsVelocityBegin + kObsVelocitySize;  // 6
inline constexpr int kObsLidarSize = kNumSectors;
inline constexpr int kObsLidarDeltaBegin = kObsLidarBegin + kObsLidarSize;  // 14
inline constexpr int kObsLidarDeltaSize = kNumSectors;
inline constexpr int kObsPrevActionBegin = kObsLidarDeltaBegin + kObsLidarDeltaSize;  // 22
inline constexpr int kObsPrevActionSize = 3;
inline constexpr int kObsMemoryBegin = kObsPrevActionBegin + kObsPrevActionSize;  // 25
inline constexpr int kObsMemorySize = 4;
inline constexpr int kObsOmegaBegin = kObsMemoryBegin + kObsMemorySize;  // 29
inline constexpr int kObsOmegaSize = 4;
inline constexpr int kObsDim = kObsOmegaBegin + kObsOmegaSize;  // 33
static_assert(kObsDim == 33, "S6: d_obs = 33");

// The blocks above in index order, with the range every entry of a block lies in (the table at
// the top): what a binding reads for the observation space instead of retyping it.
struct ObsBlock {
  const char* name;  // as ObsFieldName names the block's indices
  int begin;         // first index
  int size;          // entries
  float low;         // every entry lies in [low, high]
  float high;
};
inline constexpr int kNumObsBlocks = 7;
inline constexpr std::array<ObsBlock, kNumObsBlocks> kObsBlocks = {{
    {"goal", kObsGoalBegin, kObsGoalSize, -1.0f, 1.0f},
    {"velocity", kObsVelocityBegin, kObsVelocitySize, -1.0f, 1.0f},
    {"lidar", kObsLidarBegin, kObsLidarSize, 0.0f, 1.0f},
    {"lidar_delta", kObsLidarDeltaBegin, kObsLidarDeltaSize, -1.0f, 1.0f},
    {"prev_action", kObsPrevActionBegin, kObsPrevActionSize, -1.0f, 1.0f},
    {"memory", kObsMemoryBegin, kObsMemorySize, 0.0f, 1.0f},
    {"omega", kObsOmegaBegin, kObsOmegaSize, 0.0f, 1.0f},
}};

// True when the blocks cover [0, kObsDim) in order, each after the one before.
constexpr bool ObsBlocksTileTheObservation() {
  int next = 0;
  for (const ObsBlock& b : kObsBlocks) {
    if (b.begin != next || b.size <= 0 || !(b.low < b.high)) return false;
    next += b.size;
  }
  return next == kObsDim;
}
static_assert(ObsBlocksTileTheObservation(), "kObsBlocks must list every observation index once, in order");

// Offsets inside the memory block (indices 25-28).
inline constexpr int kMemNovelty = 0;     // 1/sqrt(n+1) of the current cell
inline constexpr int kMemUniqueRatio = 1; // rho over the last W steps
inline constexpr int kMemSpan = 2;        // trajectory span over W / span scale, clipped to 1
inline constexpr int kMemIntervention = 3;  // intervention active (0/1)

// Offsets inside the omega block (indices 29-32), paper eq. (omega components).
inline constexpr int kOmegaDead = 0;
inline constexpr int kOmegaWall = 1;
inline constexpr int kOmegaNarrow = 2;
inline constexpr int kOmegaOpen = 3;

// Action: (forward, lateral, vertical) velocity command in [-1, 1]^3 (S2).
inline constexpr int kActionDim = 3;

// MAPPO's 21-dim view (S6): indices 0-13 and 22-28, i.e. no LiDAR delta and no omega.
inline constexpr int kMappoObsDim = (kObsLidarBegin + kObsLidarSize) + (kObsPrevActionSize + kObsMemorySize);
static_assert(kMappoObsDim == 21, "S6: MAPPO observation has 21 entries");

using Observation = Eigen::Matrix<float, kObsDim, 1>;
using MappoObservation = Eigen::Matrix<float, kMappoObsDim, 1>;
using SectorReadings = Eigen::Matrix<float, kNumSectors, 1>;  // normalised, in [0, 1]
using MemoryFeatures = Eigen::Matrix<float, kObsMemorySize, 1>;
using Omega = Eigen::Vector4d;  // (dead, wall, narrow, open), each in [0, 1]

// An observation layout at run time: the blocks of one agent's observation vector in index order.
// The paper's blocks (kObsBlocks, indices 0-32) always come first, so their names and indices above
// hold in every layout; an ObsConfig switch may append blocks after them (ObservationLayout,
// obs/observation.hpp). Learners size their networks from dim(), and checkpoints record
// Describe() and refuse another layout.
class ObsLayout {
 public:
  // The paper's 33 entries (kObsBlocks).
  ObsLayout();
  static const ObsLayout& Paper();
  // Adds a block after the last one (`name` must outlive the layout: a string literal); throws on
  // an empty or duplicate name, size < 1 or low >= high.
  void Append(const char* name, int size, float low, float high);

  int dim() const { return dim_; }
  const std::vector<ObsBlock>& blocks() const { return blocks_; }
  bool is_paper() const { return dim_ == kObsDim; }
  // The block named `name`, nullptr if the layout has none.
  const ObsBlock* Find(std::string_view name) const;
  // The name of the block holding `index` ("?" outside [0, dim())), for messages.
  const char* FieldName(int index) const;
  // "goal:3,velocity:3,...,omega:4" (names and sizes in order), what checkpoints record.
  std::string Describe() const;
  bool operator==(const ObsLayout& other) const { return Describe() == other.Describe(); }
  bool operator!=(const ObsLayout& other) const { return !(*this == other); }

 private:
  std::vector<ObsBlock> blocks_;
  int dim_ = 0;
};

// The observation indices MAPPO sees, in order.
std::array<int, kMappoObsDim> MappoObsIndices();

// The name of the block holding observation index `index` ("goal", "velocity", "lidar",
// "lidar_delta", "prev_action", "memory", "omega"; "?" outside [0, kObsDim)), for messages.
const char* ObsFieldName(int index);

}  // namespace coopnav
