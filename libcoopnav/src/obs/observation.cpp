#include "coopnav/obs/observation.hpp"

#include <cmath>

#include "coopnav/core/error.hpp"

namespace coopnav {

std::array<int, kMappoObsDim> MappoObsIndices() {
  std::array<int, kMappoObsDim> idx{};
  int n = 0;
  for (int i = kObsGoalBegin; i < kObsLidarBegin + kObsLidarSize; ++i) idx[n++] = i;
  for (int i = kObsPrevActionBegin; i < kObsMemoryBegin + kObsMemorySize; ++i) idx[n++] = i;
  return idx;
}

ObsLayout ObservationLayout(const ObsConfig& config) {
  ObsLayout layout = ObsLayout::Paper();
  if (config.guide) layout.Append("guide", kPathGuideWidth, kPathGuideRange.low, kPathGuideRange.high);
  if (config.scan) layout.Append("scan", FineLidarWidth(config.scan->sectors), kFineLidarRange.low, kFineLidarRange.high);
  if (config.teammates)
    layout.Append("teammates", TeammatesWidth(config.teammates->count), kTeammatesRange.low, kTeammatesRange.high);
  return layout;
}

SectorReadings EncodeLidar(const SectorReadings& reading, double log_scale) {
  if (log_scale <= 0.0) return reading;
  const float c = static_cast<float>(log_scale);
  const float norm = 1.0f / std::log1p(c);
  return reading.unaryExpr([c, norm](float r) { return std::log1p(c * r) * norm; });
}

Observation BuildObservation(const AgentObsInput& in, const ObsScales& scales, double theta) {
  Observation o;
  Eigen::Vector3d to_goal = (in.goal - in.position) / scales.d_max;
  if (scales.d_z > 0.0) to_goal.z() = (in.goal.z() - in.position.z()) / scales.d_z;
  const Eigen::Vector3d vel(in.velocity.x() / scales.v_max_xy, in.velocity.y() / scales.v_max_xy,
                            in.velocity.z() / scales.v_max_z);
  o.segment<kObsGoalSize>(kObsGoalBegin) = to_goal.cast<float>();
  o.segment<kObsVelocitySize>(kObsVelocityBegin) = vel.cast<float>();
  const SectorReadings lidar = EncodeLidar(in.lidar ? *in.lidar : in.sectors, scales.lidar_log);
  o.segment<kObsLidarSize>(kObsLidarBegin) = lidar;
  // Positive when the obstacle came closer (S6).
  o.segment<kObsLidarDeltaSize>(kObsLidarDeltaBegin) =
      EncodeLidar(in.prev_lidar ? *in.prev_lidar : in.prev_sectors, scales.lidar_log) - lidar;
  o.segment<kObsPrevActionSize>(kObsPrevActionBegin) = in.prev_action.cast<float>();
  o.segment<kObsMemorySize>(kObsMemoryBegin) = in.memory;
  o.segment<kObsOmegaSize>(kObsOmegaBegin) = ComputeOmega(in.sectors, theta).cast<float>();
  return o;
}

MappoObservation MappoView(const Observation& obs) {
  static const std::array<int, kMappoObsDim> kIdx = MappoObsIndices();
  MappoObservation m;
  for (int i = 0; i < kMappoObsDim; ++i) m[i] = obs[kIdx[i]];
  return m;
}

Eigen::VectorXf GlobalState(const ObsMatrix& obs) {
  // Row-major storage is already [o_1 || ... || o_N].
  return Eigen::Map<const Eigen::VectorXf>(obs.data(), obs.size());
}

Eigen::VectorXf CriticInput(const ObsMatrix& obs, const Eigen::MatrixX3d& joint_action) {
  COOPNAV_THROW_UNLESS(joint_action.rows() == obs.rows(),
                       "CriticInput: " << obs.rows() << " observations but " << joint_action.rows() << " actions");
  const Eigen::Index n = obs.rows();
  const Eigen::Index d = obs.cols();
  Eigen::VectorXf x(n * d + n * kActionDim);
  x.head(n * d) = GlobalState(obs);
  for (Eigen::Index i = 0; i < n; ++i)
    x.segment<kActionDim>(n * d + i * kActionDim) = joint_action.row(i).transpose().cast<float>();
  return x;
}

ObservationWindow::ObservationWindow(int length, int width) : length_(length), width_(width) {
  COOPNAV_THROW_UNLESS(length >= 1, "observation window length must be >= 1, got " << length);
  COOPNAV_THROW_UNLESS(width >= 1, "observation window width must be >= 1, got " << width);
  ring_.setZero(length, width);
}

void ObservationWindow::Reset(const Eigen::Ref<const Eigen::VectorXf>& first) {
  COOPNAV_THROW_UNLESS(first.size() == width_,
                       "ObservationWindow: expected an observation of " << width_ << " entries, got " << first.size());
  ring_.rowwise() = first.transpose();
  head_ = 0;
}

void ObservationWindow::Push(const Eigen::Ref<const Eigen::VectorXf>& obs) {
  COOPNAV_THROW_UNLESS(obs.size() == width_,
                       "ObservationWindow: expected an observation of " << width_ << " entries, got " << obs.size());
  ring_.row(head_) = obs.transpose();  // overwrite the oldest; it becomes the newest
  head_ = (head_ + 1) % length_;
}

void ObservationWindow::Ordered(ObsMatrix* out) const {
  out->resize(length_, width_);
  for (int r = 0; r < length_; ++r) out->row(r) = ring_.row((head_ + r) % length_);
}

Eigen::Map<const Eigen::VectorXf> ObservationWindow::newest() const {
  return Eigen::Map<const Eigen::VectorXf>(ring_.row((head_ + length_ - 1) % length_).data(), width_);
}

}  // namespace coopnav
