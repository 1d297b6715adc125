// The replay buffer R (SPEC S10): a preallocated ring of team steps. Each team step is stored
// once: every agent's observation and the next observation (N x d_obs), the EXECUTED action
// (N x A, after any intervention override), the critic's scalar reward r_t = r_team + sum_i r_i,
// the terminal flag (true termination only, never a time-limit truncation), the scenario and
// start-goal pair ids, and the step's index inside its episode.
//
// The actors' K-windows are rebuilt at sample time: the window of step t holds the observations
// of steps t-K+1 .. t of the same episode, oldest first, padded at the episode start with copies
// of the episode's first observation (as the environment fills the window at reset, SPEC S6). The
// next-state window is the same window shifted by one with next_obs appended, padded likewise.
// If the ring has already overwritten the episode's first steps, the padding repeats the oldest
// observation still stored.
#pragma once

#include <cstdint>
#include <vector>

#include <string>

#include "coopnav/core/rng.hpp"
#include "coopnav/nn/safetensors.hpp"
#include "coopnav/nn/tape.hpp"

namespace coopnav {

using RlMatrix = nn::Matrix;  // row-major float (rows x cols)

// One team step, as the trainer hands it over. Shapes are checked.
struct TeamStep {
  const RlMatrix* obs = nullptr;       // (N x d_obs) o_t of every agent
  const RlMatrix* next_obs = nullptr;  // (N x d_obs) o_{t+1}
  const RlMatrix* action = nullptr;    // (N x A) executed a_t, in [-1, 1]
  float reward = 0.0f;                 // r_t = r_team + sum_i r_i
  bool done = false;                   // terminal (not truncation): no bootstrap from o_{t+1}
  bool episode_start = false;          // o_t is the first observation of its episode
  int scenario_id = 0;
  int pair_id = 0;
};

// A sampled minibatch. Reused between calls: same-sized samples do not allocate.
struct ReplayBatch {
  std::vector<RlMatrix> windows;       // per agent (B*K x d_obs), row b*K + k, k = K-1 newest
  std::vector<RlMatrix> next_windows;  // per agent (B*K x d_obs), windows of o_{t+1}
  RlMatrix state;                      // (B x N*d_obs) concat of the agents' o_t (critic input s)
  RlMatrix next_state;                 // (B x N*d_obs) s'
  RlMatrix actions;                    // (B x N*A) joint executed action, agent-major
  RlMatrix reward;                     // (B x 1)
  RlMatrix done;                       // (B x 1) 1 = terminal
  std::vector<int> scenario_id;        // (B)
  std::vector<int> pair_id;            // (B)

  int batch_size() const { return static_cast<int>(reward.rows()); }
};

class ReplayBuffer {
 public:
  ReplayBuffer(int capacity, int num_agents, int window, int obs_dim = 33, int action_dim = 3);

  void Add(const TeamStep& step);
  void Clear();

  // `batch_size` uniform draws (with replacement) from the stored steps.
  void Sample(int batch_size, Rng& rng, ReplayBatch* batch) const;
  // The steps at logical positions (0 = oldest stored, size()-1 = newest); for tests and replays.
  void Gather(const std::vector<int>& positions, ReplayBatch* batch) const;

  // Checkpoint I/O: the stored steps as tensors named `prefix` + "...".
  void SaveTensors(const std::string& prefix, nn::TensorMap* out) const;
  // Restores what SaveTensors wrote; throws naming `source` if shapes disagree with this buffer.
  void LoadTensors(const nn::TensorMap& in, const std::string& prefix, const std::string& source);

  int size() const { return size_; }
  int capacity() const { return capacity_; }
  int num_agents() const { return num_agents_; }
  int window() const { return window_; }
  int obs_dim() const { return obs_dim_; }
  int action_dim() const { return action_dim_; }

 private:
  int Slot(int position) const;  // logical position -> ring slot
  void FillSample(int b, int slot, ReplayBatch* batch) const;

  int capacity_, num_agents_, window_, obs_dim_, action_dim_;
  int head_ = 0;  // next slot to write
  int size_ = 0;
  RlMatrix obs_;       // (capacity x N*d_obs)
  RlMatrix next_obs_;  // (capacity x N*d_obs)
  RlMatrix actions_;   // (capacity x N*A)
  std::vector<float> reward_;
  std::vector<std::uint8_t> done_;
  std::vector<int> scenario_, pair_;
  std::vector<int> step_in_episode_;  // 0 at an episode's first step
};

// Resizes `m` to (rows x cols) only if its shape differs (no heap traffic in the steady state).
inline void EnsureShape(RlMatrix* m, Eigen::Index rows, Eigen::Index cols) {
  if (m->rows() != rows || m->cols() != cols) m->resize(rows, cols);
}

}  // namespace coopnav
