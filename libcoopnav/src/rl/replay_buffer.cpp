#include "coopnav/rl/replay_buffer.hpp"

#include <algorithm>
#include <cmath>

#include "coopnav/core/error.hpp"
#include "rl/tensor_io.hpp"

namespace coopnav {

ReplayBuffer::ReplayBuffer(int capacity, int num_agents, int window, int obs_dim, int action_dim)
    : capacity_(capacity), num_agents_(num_agents), window_(window), obs_dim_(obs_dim), action_dim_(action_dim) {
  COOPNAV_THROW_UNLESS(capacity > 0, "ReplayBuffer: capacity: expected > 0, got " << capacity);
  COOPNAV_THROW_UNLESS(num_agents > 0, "ReplayBuffer: num_agents: expected > 0, got " << num_agents);
  COOPNAV_THROW_UNLESS(window > 0, "ReplayBuffer: window: expected > 0, got " << window);
  COOPNAV_THROW_UNLESS(obs_dim > 0 && action_dim > 0,
                       "ReplayBuffer: expected positive obs_dim and action_dim, got " << obs_dim << ", " << action_dim);
  obs_.setZero(capacity, num_agents * obs_dim);
  next_obs_.setZero(capacity, num_agents * obs_dim);
  actions_.setZero(capacity, num_agents * action_dim);
  reward_.assign(static_cast<std::size_t>(capacity), 0.0f);
  done_.assign(static_cast<std::size_t>(capacity), 0);
  scenario_.assign(static_cast<std::size_t>(capacity), 0);
  pair_.assign(static_cast<std::size_t>(capacity), 0);
  step_in_episode_.assign(static_cast<std::size_t>(capacity), 0);
}

void ReplayBuffer::Clear() {
  head_ = 0;
  size_ = 0;
}

void ReplayBuffer::Add(const TeamStep& step) {
  COOPNAV_THROW_UNLESS(step.obs && step.next_obs && step.action, "ReplayBuffer::Add: obs, next_obs and action are required");
  COOPNAV_THROW_UNLESS(step.obs->rows() == num_agents_ && step.obs->cols() == obs_dim_ &&
                           step.next_obs->rows() == num_agents_ && step.next_obs->cols() == obs_dim_,
                       "ReplayBuffer::Add: expected obs and next_obs of " << num_agents_ << " x " << obs_dim_ << ", got "
                           << step.obs->rows() << " x " << step.obs->cols() << " and " << step.next_obs->rows()
                           << " x " << step.next_obs->cols());
  COOPNAV_THROW_UNLESS(step.action->rows() == num_agents_ && step.action->cols() == action_dim_,
                       "ReplayBuffer::Add: expected action of " << num_agents_ << " x " << action_dim_ << ", got "
                           << step.action->rows() << " x " << step.action->cols());
  COOPNAV_THROW_UNLESS(std::isfinite(step.reward), "ReplayBuffer::Add: non-finite reward " << step.reward);
  const int slot = head_;
  const int prev = (head_ - 1 + capacity_) % capacity_;
  const bool start = step.episode_start || size_ == 0;
  step_in_episode_[slot] = start ? 0 : step_in_episode_[prev] + 1;
  for (int i = 0; i < num_agents_; ++i) {
    obs_.block(slot, i * obs_dim_, 1, obs_dim_) = step.obs->row(i);
    next_obs_.block(slot, i * obs_dim_, 1, obs_dim_) = step.next_obs->row(i);
    actions_.block(slot, i * action_dim_, 1, action_dim_) = step.action->row(i);
  }
  reward_[slot] = step.reward;
  done_[slot] = step.done ? 1 : 0;
  scenario_[slot] = step.scenario_id;
  pair_[slot] = step.pair_id;
  head_ = (head_ + 1) % capacity_;
  size_ = std::min(size_ + 1, capacity_);
}

int ReplayBuffer::Slot(int position) const {
  const int oldest = size_ < capacity_ ? 0 : head_;
  return (oldest + position) % capacity_;
}

void ReplayBuffer::FillSample(int b, int slot, ReplayBatch* batch) const {
  const int oldest = size_ < capacity_ ? 0 : head_;
  const int older_stored = (slot - oldest + capacity_) % capacity_;  // steps stored before this one
  const int back = std::min({step_in_episode_[slot], window_ - 1, older_stored});
  const int row0 = b * window_;
  for (int i = 0; i < num_agents_; ++i) {
    RlMatrix& w = batch->windows[static_cast<std::size_t>(i)];
    RlMatrix& nw = batch->next_windows[static_cast<std::size_t>(i)];
    for (int k = 0; k < window_; ++k) {
      const int offset = window_ - 1 - k;  // steps before t
      const int s = (slot - std::min(offset, back) + capacity_) % capacity_;
      w.row(row0 + k) = obs_.block(s, i * obs_dim_, 1, obs_dim_);
      if (k == window_ - 1) {
        nw.row(row0 + k) = next_obs_.block(slot, i * obs_dim_, 1, obs_dim_);
      } else {
        const int ns = (slot - std::min(offset - 1, back) + capacity_) % capacity_;
        nw.row(row0 + k) = obs_.block(ns, i * obs_dim_, 1, obs_dim_);
      }
    }
  }
  batch->state.row(b) = obs_.row(slot);
  batch->next_state.row(b) = next_obs_.row(slot);
  batch->actions.row(b) = actions_.row(slot);
  batch->reward(b, 0) = reward_[slot];
  batch->done(b, 0) = done_[slot] ? 1.0f : 0.0f;
  batch->scenario_id[static_cast<std::size_t>(b)] = scenario_[slot];
  batch->pair_id[static_cast<std::size_t>(b)] = pair_[slot];
}

namespace {
void ShapeBatch(int b, int n, int k, int d, int a, ReplayBatch* batch) {
  batch->windows.resize(static_cast<std::size_t>(n));
  batch->next_windows.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    EnsureShape(&batch->windows[static_cast<std::size_t>(i)], b * k, d);
    EnsureShape(&batch->next_windows[static_cast<std::size_t>(i)], b * k, d);
  }
  EnsureShape(&batch->state, b, n * d);
  EnsureShape(&batch->next_state, b, n * d);
  EnsureShape(&batch->actions, b, n * a);
  EnsureShape(&batch->reward, b, 1);
  EnsureShape(&batch->done, b, 1);
  batch->scenario_id.resize(static_cast<std::size_t>(b));
  batch->pair_id.resize(static_cast<std::size_t>(b));
}
}  // namespace

void ReplayBuffer::Sample(int batch_size, Rng& rng, ReplayBatch* batch) const {
  COOPNAV_THROW_UNLESS(size_ > 0, "ReplayBuffer::Sample: the buffer is empty");
  COOPNAV_THROW_UNLESS(batch_size > 0, "ReplayBuffer::Sample: batch_size: expected > 0, got " << batch_size);
  ShapeBatch(batch_size, num_agents_, window_, obs_dim_, action_dim_, batch);
  for (int b = 0; b < batch_size; ++b) {
    const int position = static_cast<int>(rng.UniformInt(static_cast<std::uint64_t>(size_)));
    FillSample(b, Slot(position), batch);
  }
}

void ReplayBuffer::Gather(const std::vector<int>& positions, ReplayBatch* batch) const {
  const int n = static_cast<int>(positions.size());
  COOPNAV_THROW_UNLESS(n > 0, "ReplayBuffer::Gather: no positions");
  ShapeBatch(n, num_agents_, window_, obs_dim_, action_dim_, batch);
  for (int b = 0; b < n; ++b) {
    const int p = positions[static_cast<std::size_t>(b)];
    COOPNAV_THROW_UNLESS(p >= 0 && p < size_, "ReplayBuffer::Gather: position " << p << " outside [0, " << size_ << ")");
    FillSample(b, Slot(p), batch);
  }
}

void ReplayBuffer::SaveTensors(const std::string& prefix, nn::TensorMap* out) const {
  // Slots [0, size_) are exactly the used ones (the ring fills from slot 0).
  (*out)[prefix + "obs"] = detail::MatrixTensor(obs_.topRows(size_));
  (*out)[prefix + "next_obs"] = detail::MatrixTensor(next_obs_.topRows(size_));
  (*out)[prefix + "actions"] = detail::MatrixTensor(actions_.topRows(size_));
  std::vector<float> reward(reward_.begin(), reward_.begin() + size_), done, scenario, pair, step;
  for (int k = 0; k < size_; ++k) {
    done.push_back(done_[k]);
    scenario.push_back(static_cast<float>(scenario_[k]));
    pair.push_back(static_cast<float>(pair_[k]));
    step.push_back(static_cast<float>(step_in_episode_[k]));
  }
  (*out)[prefix + "reward"] = detail::VectorTensor(reward);
  (*out)[prefix + "done"] = detail::VectorTensor(done);
  (*out)[prefix + "scenario"] = detail::VectorTensor(scenario);
  (*out)[prefix + "pair"] = detail::VectorTensor(pair);
  (*out)[prefix + "step_in_episode"] = detail::VectorTensor(step);
  (*out)[prefix + "meta"] = detail::VectorTensor({static_cast<float>(head_), static_cast<float>(size_),
                                                  static_cast<float>(capacity_), static_cast<float>(num_agents_)});
}

void ReplayBuffer::LoadTensors(const nn::TensorMap& in, const std::string& prefix, const std::string& source) {
  const nn::Tensor& meta = detail::NeedTensor(in, prefix + "meta", source);
  COOPNAV_THROW_UNLESS(meta.data.size() == 4, source << ": " << prefix << "meta: expected 4 values");
  const int head = static_cast<int>(meta.data[0]), size = static_cast<int>(meta.data[1]);
  COOPNAV_THROW_UNLESS(static_cast<int>(meta.data[2]) == capacity_ && static_cast<int>(meta.data[3]) == num_agents_,
                       source << ": replay buffer of capacity " << meta.data[2] << " for " << meta.data[3]
                              << " agents, this run has " << capacity_ << " for " << num_agents_);
  COOPNAV_THROW_UNLESS(size >= 0 && size <= capacity_ && head >= 0 && head < capacity_, source << ": bad replay meta");
  RlMatrix m;
  detail::LoadRows(in, prefix + "obs", size, source, &m, &obs_);
  detail::LoadRows(in, prefix + "next_obs", size, source, &m, &next_obs_);
  detail::LoadRows(in, prefix + "actions", size, source, &m, &actions_);
  auto vec = [&](const char* name) -> const std::vector<float>& { return detail::NeedValues(in, prefix + name, size, source); };
  const auto& reward = vec("reward");
  const auto& done = vec("done");
  const auto& scenario = vec("scenario");
  const auto& pair = vec("pair");
  const auto& step = vec("step_in_episode");
  for (int k = 0; k < size; ++k) {
    reward_[k] = reward[k];
    done_[k] = done[k] != 0.0f;
    scenario_[k] = static_cast<int>(scenario[k]);
    pair_[k] = static_cast<int>(pair[k]);
    step_in_episode_[k] = static_cast<int>(step[k]);
  }
  head_ = head;
  size_ = size;
}

}  // namespace coopnav
