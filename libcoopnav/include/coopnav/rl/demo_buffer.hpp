// The hierarchical demo buffers with graded cloning (SPEC S10, paper "Hierarchical Demo Buffer
// with Graded Cloning" and "Training Procedure").
//
// CoopDemoBuffer (D_coop): whole trajectories of episodes in which every agent arrived with an
// arrival gap <= tau_gap. Occupancy is counted in transitions, a trajectory stored c times
// counting c * length. Three nested quotas: M_pair per (scenario, pair), M_maze per scenario,
// M_coop in total. A new trajectory that does not fit evicts, level by level:
//   pair and scenario level: the lowest-scored trajectory of that pair / scenario (oldest first on
//     ties), only if it scores strictly lower than the newcomer; otherwise the newcomer is refused;
//   total level: the lowest-scored trajectory of the scenario holding the most transitions (lowest
//     id on ties), so one easy scenario cannot crowd the others out; when that is the newcomer's
//     own scenario the strict score rule applies again.
// The plan is made first and applied only if the newcomer fits, so a refusal changes nothing.
// Quality score (higher is better, our weights in MasacConfig):
//   score = -(w_gap * gap + w_len * length + w_col * collisions)
// "The best trajectories are stored more than once": no collision and gap <= duplicate_gap_fraction
// * tau_gap -> duplicate_copies copies (one stored trajectory with a sampling weight).
//
// IndividualDemoBuffer (D^i, one per agent): the arrived agent's own steps up to its arrival, from
// episodes where exactly one agent arrived AND the episode is the current stage's scenario and
// pair; first in, first out, M_ind transitions.
//
// BC batch (paper eq. BC loss): bc_batch_size coop transitions (shared by all agents, each using
// its own window and action) and bc_batch_size of agent i's individual transitions; weights make
// L_BC_i = mean_coop ||tanh(mu) - a*||^2 + lambda * mean_ind ||tanh(mu) - a*||^2; a buffer that
// is empty contributes nothing. beta_coop = beta_min + (beta_max - beta_min) * occupancy / M_coop.
#pragma once

#include <cstdint>
#include <vector>

#include <string>

#include "coopnav/core/rng.hpp"
#include "coopnav/nn/safetensors.hpp"
#include "coopnav/rl/config.hpp"
#include "coopnav/rl/masac.hpp"
#include "coopnav/rl/replay_buffer.hpp"

namespace coopnav {

// One finished episode, as the trainer hands it over.
struct EpisodeTrajectory {
  RlMatrix observations;           // (T x N*d_obs) o_t of every agent (agent-major), t = 0..T-1
  RlMatrix actions;                // (T x N*A) executed a_t
  std::vector<int> arrival_step;   // per agent: step index t at which it arrived, -1 if it did not
  int collisions = 0;              // collision events in the episode (any agent)
  int scenario_id = 0;
  int pair_id = 0;

  int length() const { return static_cast<int>(observations.rows()); }
};

// What the curriculum is training on now.
struct StageInfo {
  int scenario_id = 0;
  int pair_id = 0;
};

enum class DemoOutcome {
  kDisabled,            // demo buffers switched off
  kNoArrival,           // nobody arrived, or more than one but not all
  kCoopStored,
  kCoopGapTooLarge,     // all arrived but the gap exceeds tau_gap
  kCoopRefused,         // a quota is full of better trajectories (or the trajectory is too long)
  kIndividualStored,
  kIndividualOffStage,  // exactly one arrived, but not on the current stage's scenario and pair
};

struct CoopEntry {
  RlMatrix observations;  // (T x N*d_obs)
  RlMatrix actions;       // (T x N*A)
  double score = 0.0;
  int copies = 1;
  int scenario_id = 0;
  int pair_id = 0;
  std::uint64_t serial = 0;  // insertion order (oldest first on ties)

  int length() const { return static_cast<int>(observations.rows()); }
  int transitions() const { return length() * copies; }
};

class CoopDemoBuffer {
 public:
  // Episodes of `num_agents` agents with observations of `obs_dim` entries each.
  CoopDemoBuffer(const MasacConfig& config, int num_agents, int obs_dim = kObsDim);

  // Applies the quotas and replacement; the caller has checked "all arrived, gap <= tau_gap".
  // Returns false if refused (nothing changed).
  bool Add(const EpisodeTrajectory& trajectory);
  double Score(const EpisodeTrajectory& trajectory) const;
  int Copies(const EpisodeTrajectory& trajectory) const;

  int occupancy() const { return occupancy_; }  // transitions, counting copies
  double occupancy_fraction() const;
  int ScenarioOccupancy(int scenario_id) const;
  int PairOccupancy(int scenario_id, int pair_id) const;
  const std::vector<CoopEntry>& entries() const { return entries_; }

  // (entry, step) of `m` transitions drawn uniformly over all stored copies.
  void SampleSteps(int m, Rng& rng, std::vector<std::pair<int, int>>* out) const;

  // Checkpoint I/O: the buffer's contents as tensors named `prefix` + "...".
  void SaveTensors(const std::string& prefix, nn::TensorMap* out) const;
  void LoadTensors(const nn::TensorMap& in, const std::string& prefix, const std::string& source);

 private:
  void RebuildPrefix();

  MasacConfig config_;
  int num_agents_;
  int obs_dim_;
  std::vector<CoopEntry> entries_;
  std::vector<int> prefix_;  // cumulative transitions
  int occupancy_ = 0;
  std::uint64_t next_serial_ = 0;
};

class IndividualDemoBuffer {
 public:
  explicit IndividualDemoBuffer(int capacity, int obs_dim = kObsDim);

  // observations (T x d_obs), actions (T x A) of one agent; evicts the oldest trajectories until
  // it fits. A trajectory longer than the capacity is refused (returns false).
  bool Add(const RlMatrix& observations, const RlMatrix& actions);
  int occupancy() const { return occupancy_; }
  int num_trajectories() const { return static_cast<int>(obs_.size()); }
  const RlMatrix& trajectory_observations(int j) const { return obs_[static_cast<std::size_t>(j)]; }
  const RlMatrix& trajectory_actions(int j) const { return act_[static_cast<std::size_t>(j)]; }
  void SampleSteps(int m, Rng& rng, std::vector<std::pair<int, int>>* out) const;

  // Checkpoint I/O: the buffer's contents as tensors named `prefix` + "...".
  void SaveTensors(const std::string& prefix, nn::TensorMap* out) const;
  void LoadTensors(const nn::TensorMap& in, const std::string& prefix, const std::string& source);

 private:
  int capacity_;
  int obs_dim_;
  std::vector<RlMatrix> obs_, act_;  // oldest first
  int occupancy_ = 0;
};

class DemoBuffers {
 public:
  DemoBuffers(const MasacConfig& config, int num_agents, int window, int obs_dim = kObsDim);

  // Routes a finished episode by the paper's rules (Algorithm 1).
  DemoOutcome OnEpisodeEnd(const EpisodeTrajectory& trajectory, const StageInfo& stage);

  float Beta() const;
  // Fills the BC batch of every agent (rows 0 .. Mc-1 coop, then individual) and its beta.
  void SampleBc(Rng& rng, BcBatch* batch) const;

  const CoopDemoBuffer& coop() const { return coop_; }
  const IndividualDemoBuffer& individual(int agent) const { return individual_.at(static_cast<std::size_t>(agent)); }

  // Checkpoint I/O: the buffer's contents as tensors named `prefix` + "...".
  void SaveTensors(const std::string& prefix, nn::TensorMap* out) const;
  void LoadTensors(const nn::TensorMap& in, const std::string& prefix, const std::string& source);

 private:
  MasacConfig config_;
  int num_agents_, window_, obs_dim_;
  CoopDemoBuffer coop_;
  std::vector<IndividualDemoBuffer> individual_;
  mutable std::vector<std::pair<int, int>> coop_steps_, ind_steps_;
};

// Writes agent `agent`'s K-window ending at step t of `observations` (T x N*d_obs) into rows
// [row, row + K) of `out` (d_obs columns), padded at the start with the first observation (SPEC S6).
void FillTrajectoryWindow(const RlMatrix& observations, int agent, int t, int window, RlMatrix* out, int row);

}  // namespace coopnav
