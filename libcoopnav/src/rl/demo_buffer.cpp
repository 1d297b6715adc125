#include "coopnav/rl/demo_buffer.hpp"

#include <algorithm>

#include "coopnav/core/error.hpp"
#include "rl/tensor_io.hpp"
#include "coopnav/obs/layout.hpp"

namespace coopnav {

void FillTrajectoryWindow(const RlMatrix& observations, int agent, int t, int window, RlMatrix* out, int row) {
  const Eigen::Index d = out->cols();  // d_obs
  for (int k = 0; k < window; ++k) {
    const int src = std::max(0, t - (window - 1 - k));
    out->row(row + k) = observations.block(src, agent * d, 1, d);
  }
}

namespace {
int ArrivalGap(const EpisodeTrajectory& tr) {
  const auto [lo, hi] = std::minmax_element(tr.arrival_step.begin(), tr.arrival_step.end());
  return *hi - *lo;
}

void CheckTrajectory(const EpisodeTrajectory& tr, int num_agents, int obs_dim) {
  COOPNAV_THROW_UNLESS(tr.length() > 0 && tr.observations.cols() == num_agents * obs_dim &&
                           tr.actions.rows() == tr.observations.rows() && tr.actions.cols() == num_agents * kActionDim &&
                           static_cast<int>(tr.arrival_step.size()) == num_agents,
                       "EpisodeTrajectory: expected (T x " << num_agents * obs_dim << ") observations, (T x "
                           << num_agents * kActionDim << ") actions and " << num_agents << " arrival steps, got ("
                           << tr.observations.rows() << " x " << tr.observations.cols() << "), ("
                           << tr.actions.rows() << " x " << tr.actions.cols() << "), " << tr.arrival_step.size());
  for (int s : tr.arrival_step)
    COOPNAV_THROW_UNLESS(s >= -1 && s < tr.length(), "EpisodeTrajectory: arrival step " << s << " outside [-1, "
                                                                                       << tr.length() << ")");
}
}  // namespace

// ---- CoopDemoBuffer ---------------------------------------------------------------------------

CoopDemoBuffer::CoopDemoBuffer(const MasacConfig& config, int num_agents, int obs_dim)
    : config_(config), num_agents_(num_agents), obs_dim_(obs_dim) {
  config_.Validate();
}

double CoopDemoBuffer::Score(const EpisodeTrajectory& tr) const {
  return -(config_.quality_gap_weight * ArrivalGap(tr) + config_.quality_length_weight * tr.length() +
           config_.quality_collision_weight * tr.collisions);
}

int CoopDemoBuffer::Copies(const EpisodeTrajectory& tr) const {
  const bool best = tr.collisions == 0 && ArrivalGap(tr) <= config_.duplicate_gap_fraction * config_.tau_gap;
  return best ? config_.duplicate_copies : 1;
}

double CoopDemoBuffer::occupancy_fraction() const {
  return std::min(1.0, static_cast<double>(occupancy_) / config_.coop_capacity);
}

int CoopDemoBuffer::ScenarioOccupancy(int scenario_id) const {
  int n = 0;
  for (const auto& e : entries_)
    if (e.scenario_id == scenario_id) n += e.transitions();
  return n;
}

int CoopDemoBuffer::PairOccupancy(int scenario_id, int pair_id) const {
  int n = 0;
  for (const auto& e : entries_)
    if (e.scenario_id == scenario_id && e.pair_id == pair_id) n += e.transitions();
  return n;
}

bool CoopDemoBuffer::Add(const EpisodeTrajectory& tr) {
  CheckTrajectory(tr, num_agents_, obs_dim_);
  const double score = Score(tr);
  const int copies = Copies(tr);
  const int size = tr.length() * copies;
  if (size > config_.pair_quota) return false;
  std::vector<char> gone(entries_.size(), 0);
  auto usage = [&](auto match) {
    int n = 0;
    for (std::size_t j = 0; j < entries_.size(); ++j)
      if (!gone[j] && match(entries_[j])) n += entries_[j].transitions();
    return n;
  };
  // Lowest score among the matching survivors, oldest first on ties; -1 if none.
  auto worst = [&](auto match) {
    int best = -1;
    for (std::size_t j = 0; j < entries_.size(); ++j) {
      if (gone[j] || !match(entries_[j])) continue;
      if (best < 0 || entries_[j].score < entries_[static_cast<std::size_t>(best)].score) best = static_cast<int>(j);
    }
    return best;
  };
  auto same_pair = [&](const CoopEntry& e) { return e.scenario_id == tr.scenario_id && e.pair_id == tr.pair_id; };
  auto same_scenario = [&](const CoopEntry& e) { return e.scenario_id == tr.scenario_id; };
  auto any = [](const CoopEntry&) { return true; };
  auto evict_lower = [&](auto match, int quota) {
    while (usage(match) + size > quota) {
      const int j = worst(match);
      if (j < 0 || entries_[static_cast<std::size_t>(j)].score >= score) return false;
      gone[static_cast<std::size_t>(j)] = 1;
    }
    return true;
  };
  if (!evict_lower(same_pair, config_.pair_quota)) return false;
  if (!evict_lower(same_scenario, config_.scenario_quota)) return false;
  while (usage(any) + size > config_.coop_capacity) {
    // The scenario holding the most transitions gives way.
    int big = -1, big_n = -1;
    for (std::size_t j = 0; j < entries_.size(); ++j) {
      if (gone[j]) continue;
      const int s = entries_[j].scenario_id;
      const int n = usage([s](const CoopEntry& e) { return e.scenario_id == s; });
      if (n > big_n || (n == big_n && s < big)) big = s, big_n = n;
    }
    if (big < 0) return false;
    const int j = worst([big](const CoopEntry& e) { return e.scenario_id == big; });
    if (big == tr.scenario_id && entries_[static_cast<std::size_t>(j)].score >= score) return false;
    gone[static_cast<std::size_t>(j)] = 1;
  }
  std::vector<CoopEntry> kept;
  kept.reserve(entries_.size() + 1);
  for (std::size_t j = 0; j < entries_.size(); ++j)
    if (!gone[j]) kept.push_back(std::move(entries_[j]));
  CoopEntry e;
  e.observations = tr.observations;
  e.actions = tr.actions;
  e.score = score;
  e.copies = copies;
  e.scenario_id = tr.scenario_id;
  e.pair_id = tr.pair_id;
  e.serial = next_serial_++;
  kept.push_back(std::move(e));
  entries_ = std::move(kept);
  RebuildPrefix();
  return true;
}

void CoopDemoBuffer::RebuildPrefix() {
  prefix_.resize(entries_.size());
  occupancy_ = 0;
  for (std::size_t j = 0; j < entries_.size(); ++j) {
    occupancy_ += entries_[j].transitions();
    prefix_[j] = occupancy_;
  }
}

void CoopDemoBuffer::SampleSteps(int m, Rng& rng, std::vector<std::pair<int, int>>* out) const {
  out->clear();
  if (occupancy_ == 0) return;
  for (int s = 0; s < m; ++s) {
    const int u = static_cast<int>(rng.UniformInt(static_cast<std::uint64_t>(occupancy_)));
    const int j = static_cast<int>(std::upper_bound(prefix_.begin(), prefix_.end(), u) - prefix_.begin());
    const int begin = j == 0 ? 0 : prefix_[static_cast<std::size_t>(j - 1)];
    out->emplace_back(j, (u - begin) % entries_[static_cast<std::size_t>(j)].length());
  }
}

// ---- IndividualDemoBuffer ---------------------------------------------------------------------

IndividualDemoBuffer::IndividualDemoBuffer(int capacity, int obs_dim) : capacity_(capacity), obs_dim_(obs_dim) {
  COOPNAV_THROW_UNLESS(capacity > 0, "IndividualDemoBuffer: capacity: expected > 0, got " << capacity);
}

bool IndividualDemoBuffer::Add(const RlMatrix& observations, const RlMatrix& actions) {
  const int len = static_cast<int>(observations.rows());
  COOPNAV_THROW_UNLESS(len > 0 && actions.rows() == len && observations.cols() == obs_dim_ && actions.cols() == kActionDim,
                       "IndividualDemoBuffer::Add: expected (T x " << obs_dim_ << ") observations and (T x 3) actions, got ("
                           << len << " x " << observations.cols() << ") and (" << actions.rows() << " x "
                           << actions.cols() << ")");
  if (len > capacity_) return false;
  std::size_t drop = 0;
  while (occupancy_ + len > capacity_) occupancy_ -= static_cast<int>(obs_[drop++].rows());
  obs_.erase(obs_.begin(), obs_.begin() + static_cast<std::ptrdiff_t>(drop));
  act_.erase(act_.begin(), act_.begin() + static_cast<std::ptrdiff_t>(drop));
  obs_.push_back(observations);
  act_.push_back(actions);
  occupancy_ += len;
  return true;
}

void IndividualDemoBuffer::SampleSteps(int m, Rng& rng, std::vector<std::pair<int, int>>* out) const {
  out->clear();
  if (occupancy_ == 0) return;
  for (int s = 0; s < m; ++s) {
    int u = static_cast<int>(rng.UniformInt(static_cast<std::uint64_t>(occupancy_)));
    int j = 0;
    while (u >= obs_[static_cast<std::size_t>(j)].rows()) u -= static_cast<int>(obs_[static_cast<std::size_t>(j++)].rows());
    out->emplace_back(j, u);
  }
}

// ---- DemoBuffers ------------------------------------------------------------------------------

DemoBuffers::DemoBuffers(const MasacConfig& config, int num_agents, int window, int obs_dim)
    : config_(config), num_agents_(num_agents), window_(window), obs_dim_(obs_dim), coop_(config, num_agents, obs_dim) {
  for (int i = 0; i < num_agents; ++i) individual_.emplace_back(config.ind_capacity, obs_dim);
}

DemoOutcome DemoBuffers::OnEpisodeEnd(const EpisodeTrajectory& tr, const StageInfo& stage) {
  if (!config_.demo_buffers) return DemoOutcome::kDisabled;
  CheckTrajectory(tr, num_agents_, obs_dim_);
  const int arrived = static_cast<int>(std::count_if(tr.arrival_step.begin(), tr.arrival_step.end(), [](int s) { return s >= 0; }));
  if (arrived == num_agents_) {
    if (ArrivalGap(tr) > config_.tau_gap) return DemoOutcome::kCoopGapTooLarge;
    return coop_.Add(tr) ? DemoOutcome::kCoopStored : DemoOutcome::kCoopRefused;
  }
  if (arrived != 1) return DemoOutcome::kNoArrival;
  if (tr.scenario_id != stage.scenario_id || tr.pair_id != stage.pair_id) return DemoOutcome::kIndividualOffStage;
  const int i = static_cast<int>(std::find_if(tr.arrival_step.begin(), tr.arrival_step.end(), [](int s) { return s >= 0; }) -
                                 tr.arrival_step.begin());
  const int len = tr.arrival_step[static_cast<std::size_t>(i)] + 1;  // its steps up to and including arrival
  const RlMatrix obs = tr.observations.block(0, i * obs_dim_, len, obs_dim_);
  const RlMatrix act = tr.actions.block(0, i * kActionDim, len, kActionDim);
  return individual_[static_cast<std::size_t>(i)].Add(obs, act) ? DemoOutcome::kIndividualStored
                                                                 : DemoOutcome::kNoArrival;
}

float DemoBuffers::Beta() const {
  return config_.beta_min + (config_.beta_max - config_.beta_min) * static_cast<float>(coop_.occupancy_fraction());
}

void DemoBuffers::SampleBc(Rng& rng, BcBatch* batch) const {
  const int m = config_.bc_batch_size;
  batch->beta = Beta();
  batch->windows.resize(static_cast<std::size_t>(num_agents_));
  batch->actions.resize(static_cast<std::size_t>(num_agents_));
  batch->weights.resize(static_cast<std::size_t>(num_agents_));
  coop_.SampleSteps(m, rng, &coop_steps_);
  const int mc = static_cast<int>(coop_steps_.size());
  for (int i = 0; i < num_agents_; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    individual_[k].SampleSteps(m, rng, &ind_steps_);
    const int mi = static_cast<int>(ind_steps_.size());
    EnsureShape(&batch->windows[k], (mc + mi) * window_, obs_dim_);
    EnsureShape(&batch->actions[k], mc + mi, kActionDim);
    EnsureShape(&batch->weights[k], mc + mi, 1);
    for (int r = 0; r < mc; ++r) {
      const CoopEntry& e = coop_.entries()[static_cast<std::size_t>(coop_steps_[static_cast<std::size_t>(r)].first)];
      const int t = coop_steps_[static_cast<std::size_t>(r)].second;
      FillTrajectoryWindow(e.observations, i, t, window_, &batch->windows[k], r * window_);
      batch->actions[k].row(r) = e.actions.block(t, i * kActionDim, 1, kActionDim);
      batch->weights[k](r, 0) = 1.0f / static_cast<float>(mc);
    }
    for (int r = 0; r < mi; ++r) {
      const int j = ind_steps_[static_cast<std::size_t>(r)].first, t = ind_steps_[static_cast<std::size_t>(r)].second;
      FillTrajectoryWindow(individual_[k].trajectory_observations(j), 0, t, window_, &batch->windows[k], (mc + r) * window_);
      batch->actions[k].row(mc + r) = individual_[k].trajectory_actions(j).row(t);
      batch->weights[k](mc + r, 0) = config_.bc_lambda / static_cast<float>(mi);
    }
  }
}

// ---- checkpoints ----------------------------------------------------------------------------

void CoopDemoBuffer::SaveTensors(const std::string& prefix, nn::TensorMap* out) const {
  std::vector<std::uint64_t> meta = {entries_.size(), next_serial_};
  for (std::size_t j = 0; j < entries_.size(); ++j) {
    const CoopEntry& e = entries_[j];
    const std::string p = prefix + std::to_string(j) + ".";
    (*out)[p + "observations"] = detail::MatrixTensor(e.observations);
    (*out)[p + "actions"] = detail::MatrixTensor(e.actions);
    (*out)[p + "meta"] = detail::PackU64({detail::DoubleBits(e.score), static_cast<std::uint64_t>(e.copies),
                                          static_cast<std::uint64_t>(e.scenario_id), static_cast<std::uint64_t>(e.pair_id), e.serial});
  }
  (*out)[prefix + "meta"] = detail::PackU64(meta);
}

void CoopDemoBuffer::LoadTensors(const nn::TensorMap& in, const std::string& prefix, const std::string& source) {
  const std::vector<std::uint64_t> meta = detail::UnpackU64(detail::NeedTensor(in, prefix + "meta", source), 2, source + ": " + prefix + "meta");
  COOPNAV_THROW_UNLESS(meta[0] <= 1000000, source << ": " << prefix << "meta: implausible entry count " << meta[0]);
  std::vector<CoopEntry> entries(meta[0]);
  for (std::size_t j = 0; j < entries.size(); ++j) {
    CoopEntry& e = entries[j];
    const std::string p = prefix + std::to_string(j) + ".";
    detail::TensorMatrix(detail::NeedTensor(in, p + "observations", source), -1, num_agents_ * obs_dim_, source + ": " + p + "observations", &e.observations);
    detail::TensorMatrix(detail::NeedTensor(in, p + "actions", source), e.observations.rows(), num_agents_ * kActionDim, source + ": " + p + "actions", &e.actions);
    const std::vector<std::uint64_t> m = detail::UnpackU64(detail::NeedTensor(in, p + "meta", source), 5, source + ": " + p + "meta");
    e.score = detail::BitsDouble(m[0]);
    e.copies = static_cast<int>(m[1]);
    e.scenario_id = static_cast<int>(m[2]);
    e.pair_id = static_cast<int>(m[3]);
    e.serial = m[4];
  }
  entries_ = std::move(entries);
  next_serial_ = meta[1];
  RebuildPrefix();
}

void IndividualDemoBuffer::SaveTensors(const std::string& prefix, nn::TensorMap* out) const {
  (*out)[prefix + "meta"] = detail::PackU64({obs_.size()});
  for (std::size_t j = 0; j < obs_.size(); ++j) {
    (*out)[prefix + std::to_string(j) + ".observations"] = detail::MatrixTensor(obs_[j]);
    (*out)[prefix + std::to_string(j) + ".actions"] = detail::MatrixTensor(act_[j]);
  }
}

void IndividualDemoBuffer::LoadTensors(const nn::TensorMap& in, const std::string& prefix, const std::string& source) {
  const std::uint64_t count = detail::UnpackU64(detail::NeedTensor(in, prefix + "meta", source), 1, source + ": " + prefix + "meta")[0];
  COOPNAV_THROW_UNLESS(count <= 1000000, source << ": " << prefix << "meta: implausible trajectory count " << count);
  std::vector<RlMatrix> obs(count), act(count);
  int occupancy = 0;
  for (std::size_t j = 0; j < count; ++j) {
    const std::string p = prefix + std::to_string(j) + ".";
    detail::TensorMatrix(detail::NeedTensor(in, p + "observations", source), -1, obs_dim_, source + ": " + p + "observations", &obs[j]);
    detail::TensorMatrix(detail::NeedTensor(in, p + "actions", source), obs[j].rows(), kActionDim, source + ": " + p + "actions", &act[j]);
    occupancy += static_cast<int>(obs[j].rows());
  }
  COOPNAV_THROW_UNLESS(occupancy <= capacity_, source << ": " << prefix << ": " << occupancy << " transitions exceed the capacity " << capacity_);
  obs_ = std::move(obs);
  act_ = std::move(act);
  occupancy_ = occupancy;
}

void DemoBuffers::SaveTensors(const std::string& prefix, nn::TensorMap* out) const {
  coop_.SaveTensors(prefix + "coop.", out);
  for (std::size_t i = 0; i < individual_.size(); ++i) individual_[i].SaveTensors(prefix + "individual." + std::to_string(i) + ".", out);
}

void DemoBuffers::LoadTensors(const nn::TensorMap& in, const std::string& prefix, const std::string& source) {
  coop_.LoadTensors(in, prefix + "coop.", source);
  for (std::size_t i = 0; i < individual_.size(); ++i) individual_[i].LoadTensors(in, prefix + "individual." + std::to_string(i) + ".", source);
}

}  // namespace coopnav
