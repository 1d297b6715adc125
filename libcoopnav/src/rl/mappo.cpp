#include "coopnav/rl/mappo.hpp"

#include <algorithm>
#include <cmath>

#include "coopnav/core/error.hpp"
#include "coopnav/nn/ops.hpp"
#include "rl/nonfinite.hpp"
#include "rl/tensor_io.hpp"

namespace coopnav {
namespace {

constexpr float kLog2Pi = 1.8378770664093453f;

nn::Tensor RngTensor(const Rng& rng) {
  return detail::PackU64(std::vector<std::uint64_t>(rng.state().begin(), rng.state().end()));
}
Rng::State RngFromTensor(const nn::Tensor& t, const std::string& source, const std::string& name) {
  const std::vector<std::uint64_t> w = detail::UnpackU64(t, 4, source + ": " + name);
  return Rng::State{w[0], w[1], w[2], w[3]};
}

// Rows of the recurrent inputs: entry e of `index` (MappoWindowRows) picks row index[e] of
// `rows_of`, or -1 row e / window of `next_rows_of`; columns [col, col + width).
void GatherWindows(const RlMatrix& rows_of, const RlMatrix& next_rows_of, const std::vector<int>& index, int window,
                   Eigen::Index col, Eigen::Index width, RlMatrix* out) {
  out->resize(static_cast<Eigen::Index>(index.size()), width);
  for (std::size_t e = 0; e < index.size(); ++e) {
    const int s = index[e];
    const Eigen::Index row = static_cast<Eigen::Index>(e);
    if (s >= 0) {
      out->row(row) = rows_of.block(s, col, 1, width);
    } else {
      out->row(row) = next_rows_of.block(row / window, col, 1, width);
    }
  }
}

// Windows per recurrent inference call: bounds the LSTM workspace (4 H x windows * K floats per buffer).
constexpr Eigen::Index kInferBlock = 512;


}  // namespace

// ---- views, GAE ---------------------------------------------------------------------------------

void MappoViews(const RlMatrix& obs, RlMatrix* views) {
  COOPNAV_THROW_UNLESS(obs.cols() == kObsDim, "MappoViews: expected (N x " << kObsDim << "), got " << obs.cols() << " columns");
  static const std::array<int, kMappoObsDim> kIndices = MappoObsIndices();
  views->resize(obs.rows(), kMappoObsDim);
  for (Eigen::Index i = 0; i < obs.rows(); ++i)
    for (int k = 0; k < kMappoObsDim; ++k) (*views)(i, k) = obs(i, kIndices[static_cast<std::size_t>(k)]);
}

void ComputeGae(const std::vector<float>& rewards, const std::vector<float>& values,
                const std::vector<float>& next_values, const std::vector<char>& terminated,
                const std::vector<char>& ends, float gamma, float lambda, std::vector<float>* advantages,
                std::vector<float>* returns) {
  const std::size_t t_len = rewards.size();
  COOPNAV_THROW_UNLESS(values.size() == t_len && next_values.size() == t_len && terminated.size() == t_len &&
                           ends.size() == t_len,
                       "ComputeGae: every sequence needs " << t_len << " entries");
  COOPNAV_THROW_UNLESS(t_len == 0 || ends[t_len - 1], "ComputeGae: the last step must end its episode");
  advantages->assign(t_len, 0.0f);
  returns->assign(t_len, 0.0f);
  // Accumulated in double: long episodes with lambda gamma ~ 0.94 sum many terms.
  double next_adv = 0.0;
  for (std::size_t k = t_len; k-- > 0;) {
    const double bootstrap = terminated[k] ? 0.0 : static_cast<double>(gamma) * next_values[k];
    const double delta = rewards[k] + bootstrap - values[k];
    const double adv = delta + (ends[k] ? 0.0 : static_cast<double>(gamma) * lambda * next_adv);
    (*advantages)[k] = static_cast<float>(adv);
    (*returns)[k] = static_cast<float>(adv + values[k]);
    next_adv = adv;
  }
}

std::vector<std::pair<int, int>> MappoChunks(const std::vector<char>& ends, int size, int length) {
  COOPNAV_THROW_UNLESS(length >= 1, "MappoChunks: length: expected >= 1, got " << length);
  COOPNAV_THROW_UNLESS(size >= 0 && static_cast<std::size_t>(size) <= ends.size(), "MappoChunks: size " << size << " out of range");
  COOPNAV_THROW_UNLESS(size == 0 || ends[static_cast<std::size_t>(size - 1)], "MappoChunks: the last step must end its episode");
  std::vector<std::pair<int, int>> chunks;
  int first = 0;
  for (int t = 0; t < size; ++t) {
    if (t + 1 - first == length || ends[static_cast<std::size_t>(t)]) {
      chunks.emplace_back(first, t + 1 - first);
      first = t + 1;
    }
  }
  return chunks;
}

std::vector<int> MappoWindowRows(const std::vector<char>& ends, int size, int window, bool next) {
  COOPNAV_THROW_UNLESS(window >= 1, "MappoWindowRows: window: expected >= 1, got " << window);
  COOPNAV_THROW_UNLESS(size >= 0 && static_cast<std::size_t>(size) <= ends.size(), "MappoWindowRows: size " << size << " out of range");
  std::vector<int> rows(static_cast<std::size_t>(size) * static_cast<std::size_t>(window));
  int episode_start = 0;
  for (int t = 0; t < size; ++t) {
    // Slot k of step t's window holds step t - (K - 1) + k (next: one later), never before the
    // episode's first step; the newest slot of the next window is step t's next_obs.
    const int newest = next ? t + 1 : t;
    for (int k = 0; k < window; ++k) {
      const int source = newest - (window - 1) + k;
      rows[static_cast<std::size_t>(t) * window + k] = next && source == t + 1 ? -1 : std::max(source, episode_start);
    }
    if (ends[static_cast<std::size_t>(t)]) episode_start = t + 1;
  }
  return rows;
}

// ---- rollout buffer -----------------------------------------------------------------------------

MappoRolloutBuffer::MappoRolloutBuffer(int num_agents, int reserve_steps) : num_agents_(num_agents) {
  COOPNAV_THROW_UNLESS(num_agents >= 1, "MappoRolloutBuffer: num_agents: expected >= 1, got " << num_agents);
  Grow(std::max(reserve_steps, 16));
}

void MappoRolloutBuffer::Grow(int capacity) {
  const int n = num_agents_;
  states_.conservativeResize(capacity, n * kObsDim);
  next_states_.conservativeResize(capacity, n * kObsDim);
  views_.conservativeResize(capacity, n * kMappoObsDim);
  raw_actions_.conservativeResize(capacity, n * kActionDim);
  log_probs_.conservativeResize(capacity, n);
  active_.conservativeResize(capacity, n);
  rewards_.resize(static_cast<std::size_t>(capacity));
  terminated_.resize(static_cast<std::size_t>(capacity));
  ends_.resize(static_cast<std::size_t>(capacity));
}

void MappoRolloutBuffer::Add(const MappoStep& s) {
  const int n = num_agents_;
  COOPNAV_THROW_UNLESS(s.obs && s.next_obs && s.raw_action && s.log_prob && s.active,
                       "MappoRolloutBuffer::Add: every field of the step is required");
  COOPNAV_THROW_UNLESS(s.obs->rows() == n && s.obs->cols() == kObsDim && s.next_obs->rows() == n &&
                           s.next_obs->cols() == kObsDim && s.raw_action->rows() == n &&
                           s.raw_action->cols() == kActionDim && s.log_prob->rows() == n &&
                           static_cast<int>(s.active->size()) == n,
                       "MappoRolloutBuffer::Add: shapes do not match " << n << " agents");
  if (size_ == states_.rows()) Grow(2 * size_);
  const int t = size_++;
  // Row-major (N x 33) is the global state [o_1 || ... || o_N] in memory order.
  states_.row(t) = Eigen::Map<const Eigen::RowVectorXf>(s.obs->data(), n * kObsDim);
  next_states_.row(t) = Eigen::Map<const Eigen::RowVectorXf>(s.next_obs->data(), n * kObsDim);
  MappoViews(*s.obs, &scratch_views_);
  views_.row(t) = Eigen::Map<const Eigen::RowVectorXf>(scratch_views_.data(), n * kMappoObsDim);
  raw_actions_.row(t) = Eigen::Map<const Eigen::RowVectorXf>(s.raw_action->data(), n * kActionDim);
  for (int i = 0; i < n; ++i) {
    log_probs_(t, i) = (*s.log_prob)(i, 0);
    active_(t, i) = (*s.active)[static_cast<std::size_t>(i)] ? 1.0f : 0.0f;
  }
  rewards_[static_cast<std::size_t>(t)] = s.reward;
  terminated_[static_cast<std::size_t>(t)] = s.terminated;
  ends_[static_cast<std::size_t>(t)] = s.end || s.terminated;
}

void MappoRolloutBuffer::DropUnfinishedEpisode() {
  while (size_ > 0 && !ends_[static_cast<std::size_t>(size_ - 1)]) --size_;
}

void MappoRolloutBuffer::SaveTensors(const std::string& prefix, nn::TensorMap* out) const {
  (*out)[prefix + "states"] = detail::MatrixTensor(states_.topRows(size_));
  (*out)[prefix + "next_states"] = detail::MatrixTensor(next_states_.topRows(size_));
  (*out)[prefix + "views"] = detail::MatrixTensor(views_.topRows(size_));
  (*out)[prefix + "raw_actions"] = detail::MatrixTensor(raw_actions_.topRows(size_));
  (*out)[prefix + "log_probs"] = detail::MatrixTensor(log_probs_.topRows(size_));
  (*out)[prefix + "active"] = detail::MatrixTensor(active_.topRows(size_));
  std::vector<float> rewards(rewards_.begin(), rewards_.begin() + size_), terminated, ends;
  for (int t = 0; t < size_; ++t) {
    terminated.push_back(terminated_[static_cast<std::size_t>(t)]);
    ends.push_back(ends_[static_cast<std::size_t>(t)]);
  }
  (*out)[prefix + "rewards"] = detail::VectorTensor(rewards);
  (*out)[prefix + "terminated"] = detail::VectorTensor(terminated);
  (*out)[prefix + "ends"] = detail::VectorTensor(ends);
  (*out)[prefix + "meta"] = detail::VectorTensor({static_cast<float>(size_), static_cast<float>(num_agents_)});
}

void MappoRolloutBuffer::LoadTensors(const nn::TensorMap& in, const std::string& prefix, const std::string& source) {
  const nn::Tensor& meta = detail::NeedTensor(in, prefix + "meta", source);
  COOPNAV_THROW_UNLESS(meta.data.size() == 2, source << ": " << prefix << "meta: expected 2 values");
  const int size = static_cast<int>(meta.data[0]);
  COOPNAV_THROW_UNLESS(static_cast<int>(meta.data[1]) == num_agents_,
                       source << ": rollout of " << meta.data[1] << " agents, this run has " << num_agents_);
  COOPNAV_THROW_UNLESS(size >= 0 && static_cast<float>(size) == meta.data[0], source << ": " << prefix << "meta: bad size " << meta.data[0]);
  if (size > states_.rows()) Grow(size);
  RlMatrix m;
  auto block = [&](const char* name, RlMatrix* dst) { detail::LoadRows(in, prefix + name, size, source, &m, dst); };
  block("states", &states_);
  block("next_states", &next_states_);
  block("views", &views_);
  block("raw_actions", &raw_actions_);
  block("log_probs", &log_probs_);
  block("active", &active_);
  auto vec = [&](const char* name) -> const std::vector<float>& { return detail::NeedValues(in, prefix + name, size, source); };
  const auto& rewards = vec("rewards");
  const auto& terminated = vec("terminated");
  const auto& ends = vec("ends");
  for (int t = 0; t < size; ++t) {
    rewards_[static_cast<std::size_t>(t)] = rewards[static_cast<std::size_t>(t)];
    terminated_[static_cast<std::size_t>(t)] = terminated[static_cast<std::size_t>(t)] != 0.0f;
    ends_[static_cast<std::size_t>(t)] = ends[static_cast<std::size_t>(t)] != 0.0f;
  }
  size_ = size;
}

// ---- losses -------------------------------------------------------------------------------------

nn::Var GaussianLogProb(nn::Tape& tape, const nn::Matrix& u, nn::Var mu, nn::Var log_sigma) {
  const nn::Var z = nn::Mul(nn::Sub(tape.Constant(u), mu), nn::Exp(-log_sigma));
  const float a = static_cast<float>(u.cols());
  return nn::Sub(nn::SumFeatures(nn::Square(z)) * -0.5f, nn::SumFeatures(log_sigma)) - 0.5f * a * kLog2Pi;
}

nn::Var ClippedSurrogateLoss(nn::Tape& tape, nn::Var log_prob, const nn::Matrix& old_log_prob,
                             const nn::Matrix& advantages, float clip_ratio) {
  const nn::Var ratio = nn::Exp(nn::Sub(log_prob, tape.Constant(old_log_prob)));
  const nn::Var adv = tape.Constant(advantages);
  // Unclipped term first: on a tie the gradient flows through it (Minimum's tie rule).
  const nn::Var surrogate = nn::Minimum(ratio * adv, nn::Clamp(ratio, 1.0f - clip_ratio, 1.0f + clip_ratio) * adv);
  return -nn::Mean(surrogate);
}

nn::Var ClippedValueLoss(nn::Tape& tape, nn::Var values, const nn::Matrix& old_values, const nn::Matrix& returns,
                         float value_clip) {
  const nn::Var r = tape.Constant(returns);
  const nn::Var e1 = nn::Square(values - r);
  if (value_clip <= 0.0f) return nn::Mean(e1) * 0.5f;
  const nn::Var v_old = tape.Constant(old_values);
  const nn::Var clipped = v_old + nn::Clamp(values - v_old, -value_clip, value_clip);
  const nn::Var e2 = nn::Square(clipped - r);
  // max(e1, e2) = -min(-e1, -e2); the unclipped error wins ties.
  return nn::Mean(-nn::Minimum(-e1, -e2)) * 0.5f;
}

void SquashCorrection(const nn::Matrix& u, nn::Matrix* out) {
  out->resize(u.rows(), 1);
  for (Eigen::Index b = 0; b < u.rows(); ++b) {
    double s = 0.0;
    for (Eigen::Index j = 0; j < u.cols(); ++j) {
      const double x = u(b, j);
      // log(1 - tanh(x)^2) = 2 (log 2 - x - softplus(-2x)), stable for large |x|.
      const double softplus = std::max(-2.0 * x, 0.0) + std::log1p(std::exp(-std::abs(2.0 * x)));
      s += 2.0 * (std::log(2.0) - x - softplus);
    }
    (*out)(b, 0) = static_cast<float>(-s);
  }
}

// ---- learner ------------------------------------------------------------------------------------

struct MappoLearner::Actor {
  nn::Lstm lstm;  // recurrent only
  nn::Mlp mlp;    // recurrent: the head on the LSTM's last hidden state
  nn::Parameter log_std{1, kActionDim, {kActionDim}};
  std::unique_ptr<nn::Adam> adam;
};

MappoLearner::MappoLearner(const MappoConfig& config, int num_agents, Rng& rng)
    : config_(config), num_agents_(num_agents) {
  config_.Validate();
  COOPNAV_THROW_UNLESS(num_agents >= 1, "MappoLearner: num_agents: expected >= 1, got " << num_agents);
  const int num_actors = config_.shared_actor ? 1 : num_agents;
  const nn::Index h = config_.hidden;
  nn::AdamConfig actor_adam{config_.actor_lr};
  actor_adam.max_grad_norm = config_.max_grad_norm;
  for (int k = 0; k < num_actors; ++k) {
    Rng init = rng.Fork(static_cast<std::uint64_t>(10 + k));
    auto a = std::make_unique<Actor>();
    std::vector<nn::NamedParameter> params;
    if (config_.recurrent) {
      a->lstm = nn::Lstm(kMappoObsDim, h, init);
      a->mlp = nn::Mlp({h, h, kActionDim}, init);
      a->lstm.CollectParameters("lstm.", &params);
    } else {
      a->mlp = nn::Mlp({kMappoObsDim, h, h, kActionDim}, init);
    }
    a->log_std.value.setConstant(config_.initial_log_std);
    a->log_std.MarkChanged();
    a->log_std.grad.setZero();
    for (const nn::NamedParameter& p : a->mlp.NamedParameters()) params.push_back(p);
    params.push_back({"log_std", &a->log_std});
    a->adam = std::make_unique<nn::Adam>(params, actor_adam);
    actors_.push_back(std::move(a));
  }
  act_lstm_ws_.resize(actors_.size());
  Rng critic_init = rng.Fork(2);
  const nn::Index ch = config_.critic_hidden;
  const nn::Index state_dim = static_cast<nn::Index>(num_agents) * kObsDim;
  std::vector<nn::NamedParameter> critic_params;
  if (config_.recurrent) {
    critic_lstm_ = nn::Lstm(state_dim, ch, critic_init);
    critic_ = nn::Mlp({ch, ch, 1}, critic_init);
    critic_lstm_.CollectParameters("lstm.", &critic_params);
  } else {
    critic_ = nn::Mlp({state_dim, ch, ch, 1}, critic_init);
  }
  for (const nn::NamedParameter& p : critic_.NamedParameters()) critic_params.push_back(p);
  nn::AdamConfig critic_adam{config_.critic_lr};
  critic_adam.max_grad_norm = config_.max_grad_norm;
  critic_adam_ = std::make_unique<nn::Adam>(critic_params, critic_adam);
  act_rng_ = rng.Fork(3);
  update_rng_ = rng.Fork(4);
}

MappoLearner::~MappoLearner() = default;

nn::Mlp& MappoLearner::actor(int k) { return actors_.at(static_cast<std::size_t>(k))->mlp; }
nn::Lstm& MappoLearner::actor_lstm(int k) { return actors_.at(static_cast<std::size_t>(k))->lstm; }
nn::Parameter& MappoLearner::log_std(int k) { return actors_.at(static_cast<std::size_t>(k))->log_std; }

nn::Var MappoLearner::ActorForward(Actor& a, const nn::Matrix& input) {
  const nn::Var x = tape_.Constant(input);
  return a.mlp.Forward(tape_, config_.recurrent ? a.lstm.Forward(tape_, x, config_.window) : x);
}

void MappoLearner::Act(const RlMatrix& obs, bool deterministic, RlMatrix* actions, RlMatrix* raw, RlMatrix* log_prob) {
  const int n = num_agents_;
  COOPNAV_THROW_UNLESS(obs.rows() == n && obs.cols() == kObsDim,
                       "MappoLearner::Act: expected (" << n << " x " << kObsDim << ") observations, got (" << obs.rows()
                                                       << " x " << obs.cols() << ")");
  COOPNAV_THROW_UNLESS(!config_.recurrent, "MappoLearner::Act: a recurrent learner acts on the history (MultiAgentObs)");
  MappoViews(obs, &views_);
  Sample(deterministic, actions, raw, log_prob);
}

void MappoLearner::Act(const MultiAgentObs& obs, bool deterministic, RlMatrix* actions, RlMatrix* raw,
                       RlMatrix* log_prob) {
  if (!config_.recurrent) {
    obs_ = obs.current;
    Act(obs_, deterministic, actions, raw, log_prob);
    return;
  }
  const int n = num_agents_, kw = config_.window;
  COOPNAV_THROW_UNLESS(obs.num_agents() == n && static_cast<int>(obs.history.size()) == n,
                       "MappoLearner::Act: expected the histories of " << n << " agents, got " << obs.history.size());
  views_.resize(static_cast<Eigen::Index>(n) * kw, kMappoObsDim);
  for (int i = 0; i < n; ++i) {
    const ObsMatrix& h = obs.history[static_cast<std::size_t>(i)];
    COOPNAV_THROW_UNLESS(h.rows() == kw, "MappoLearner::Act: agent " << i << "'s history holds " << h.rows()
                                                                     << " observations, rl.window is " << kw);
    obs_ = h;
    MappoViews(obs_, &window_views_);
    views_.middleRows(static_cast<Eigen::Index>(i) * kw, kw) = window_views_;
  }
  Sample(deterministic, actions, raw, log_prob);
}

void MappoLearner::Sample(bool deterministic, RlMatrix* actions, RlMatrix* raw, RlMatrix* log_prob) {
  const int n = num_agents_, kw = config_.window;
  actions->resize(n, kActionDim);
  if (raw) raw->resize(n, kActionDim);
  if (log_prob) log_prob->resize(n, 1);
  for (int i = 0; i < n; ++i) {
    const Actor& a = *actors_[static_cast<std::size_t>(actor_of(i))];
    // The agent's rows into a kept matrix: the layers take a Matrix, and a block would be
    // copied into a fresh temporary at every step.
    if (config_.recurrent) {
      agent_input_ = views_.middleRows(static_cast<Eigen::Index>(i) * kw, kw);
    } else {
      agent_input_ = views_.row(i);
    }
    const nn::Matrix& mu = config_.recurrent ? a.mlp.Infer(a.lstm.Infer(agent_input_, kw, &act_lstm_ws_[static_cast<std::size_t>(actor_of(i))]), &act_ws_)
                                             : a.mlp.Infer(agent_input_, &act_ws_);
    double lp = 0.0;
    for (int j = 0; j < kActionDim; ++j) {
      const float ls = std::clamp(a.log_std.value(0, j), config_.log_std_min, config_.log_std_max);
      // Every call draws the noise, deterministic or not, so the stream does not depend on it.
      const float eps = static_cast<float>(act_rng_.Normal());
      const float u = deterministic ? mu(0, j) : mu(0, j) + std::exp(ls) * eps;
      const float e = deterministic ? 0.0f : eps;
      lp += -0.5 * static_cast<double>(e) * e - ls - 0.5 * kLog2Pi;
      (*actions)(i, j) = std::tanh(u);
      if (raw) (*raw)(i, j) = u;
    }
    if (log_prob) (*log_prob)(i, 0) = static_cast<float>(lp);
  }
}

void MappoLearner::Values(const RlMatrix& states, RlMatrix* values) const {
  nn::MlpWorkspace ws;
  if (!config_.recurrent) {
    *values = critic_.Infer(states, &ws);
    return;
  }
  const Eigen::Index kw = config_.window;
  COOPNAV_THROW_UNLESS(states.rows() % kw == 0, "MappoLearner::Values: " << states.rows()
                                                    << " rows are not whole windows of " << kw);
  const Eigen::Index batch = states.rows() / kw;
  values->resize(batch, 1);
  nn::LstmWorkspace lstm_ws;
  for (Eigen::Index b = 0; b < batch; b += kInferBlock) {
    const Eigen::Index m = std::min(kInferBlock, batch - b);
    values->middleRows(b, m) = critic_.Infer(critic_lstm_.Infer(states.middleRows(b * kw, m * kw), kw, &lstm_ws), &ws);
  }
}

MappoUpdateStats MappoLearner::Update(const MappoRolloutBuffer& buffer, const MappoUpdateNoise* noise) {
  COOPNAV_THROW_UNLESS(buffer.num_agents() == num_agents_,
                       "MappoLearner::Update: buffer has " << buffer.num_agents() << " agents, learner " << num_agents_);
  COOPNAV_THROW_UNLESS(buffer.complete(), "MappoLearner::Update: the rollout ends inside an episode");
  MappoUpdateStats stats;
  const int t_len = buffer.size();
  stats.steps = t_len;
  if (t_len == 0) return stats;
  const int n = num_agents_;
  const float scale = config_.reward_scale;
  // Non-finite guard: a NaN/Inf input, value or advantage skips the update before any step; a
  // refused optimiser step stops it there (the steps before it stay applied).
  int applied = 0;
  auto stop = [&stats, &applied](std::string what) {
    stats.nonfinite = std::move(what);
    stats.skipped = applied == 0;
    return stats;
  };
  {
    using detail::DescribeNonFinite;
    using detail::Layout;
    std::string what = DescribeNonFinite(buffer.states().topRows(t_len), "rollout.states", Layout::kJointObs);
    if (what.empty()) what = DescribeNonFinite(buffer.next_states().topRows(t_len), "rollout.next_states", Layout::kJointObs);
    if (what.empty()) what = DescribeNonFinite(buffer.raw_actions().topRows(t_len), "rollout.raw_actions", Layout::kJointActions);
    if (what.empty()) what = DescribeNonFinite(buffer.log_probs().topRows(t_len), "rollout.log_probs (step x agent)");
    for (int t = 0; what.empty() && t < t_len; ++t) {
      const float r = scale * buffer.rewards()[static_cast<std::size_t>(t)];
      if (!std::isfinite(r)) what = "rollout.rewards: step " + std::to_string(t) + " = " + std::to_string(r);
    }
    if (!what.empty()) return stop(what);
  }

  std::vector<char> terminated(buffer.terminated().begin(), buffer.terminated().begin() + t_len);
  std::vector<char> ends(buffer.ends().begin(), buffer.ends().begin() + t_len);
  // Recurrent inputs: every step's K-window of states, of next states and of each agent's views
  // (rows t*K .. t*K + K - 1), rebuilt from the episodes as the environment built them.
  const bool rec = config_.recurrent;
  const int kw = rec ? config_.window : 1;
  RlMatrix state_windows, next_state_windows;
  std::vector<RlMatrix> view_windows(rec ? static_cast<std::size_t>(n) : 0);
  if (rec) {
    const std::vector<int> rows = MappoWindowRows(ends, t_len, kw, /*next=*/false);
    const std::vector<int> next_rows = MappoWindowRows(ends, t_len, kw, /*next=*/true);
    GatherWindows(buffer.states(), buffer.next_states(), rows, kw, 0, n * kObsDim, &state_windows);
    GatherWindows(buffer.states(), buffer.next_states(), next_rows, kw, 0, n * kObsDim, &next_state_windows);
    for (int i = 0; i < n; ++i)
      GatherWindows(buffer.views(), buffer.views(), rows, kw, i * kMappoObsDim, kMappoObsDim,
                    &view_windows[static_cast<std::size_t>(i)]);
  }
  // The critic's and agent i's input rows of step t.
  const RlMatrix& state_input = rec ? state_windows : buffer.states();
  auto view_rows = [&](int t, int i) -> Eigen::Block<const RlMatrix> {
    if (rec) return {view_windows[static_cast<std::size_t>(i)], static_cast<Eigen::Index>(t) * kw, 0, kw, kMappoObsDim};
    return {buffer.views(), t, i * kMappoObsDim, 1, kMappoObsDim};
  };

  // 1. Values with the pre-update critic, GAE.
  RlMatrix v_old, v_next;
  if (rec) {
    Values(state_windows, &v_old);
    Values(next_state_windows, &v_next);
  } else {
    Values(buffer.states().topRows(t_len), &v_old);
    Values(buffer.next_states().topRows(t_len), &v_next);
  }
  std::vector<float> rewards(t_len), values(t_len), next_values(t_len), adv, ret;
  // With value_norm the critic's outputs are normalised: GAE and the returns work with the
  // de-normalised values, value clipping with the normalised ones (as the reference).
  const bool vn = config_.value_norm;
  for (int t = 0; t < t_len; ++t) {
    rewards[t] = scale * buffer.rewards()[static_cast<std::size_t>(t)];
    values[t] = vn ? value_norm_.Denormalize(v_old(t, 0)) : v_old(t, 0);
    next_values[t] = vn ? value_norm_.Denormalize(v_next(t, 0)) : v_next(t, 0);
  }
  ComputeGae(rewards, values, next_values, terminated, ends, config_.gamma, config_.gae_lambda, &adv, &ret);
  for (int t = 0; t < t_len; ++t) {
    if (!std::isfinite(values[t]) || !std::isfinite(next_values[t]) || !std::isfinite(adv[t]))
      return stop("value or advantage of rollout step " + std::to_string(t) + ": V = " + std::to_string(values[t]) +
                  ", V' = " + std::to_string(next_values[t]) + ", A = " + std::to_string(adv[t]));
  }

  // 2. Statistics and advantage normalisation over the active agent-steps.
  double sum = 0.0, sq = 0.0, count = 0.0, r_mean = 0.0, r_sq = 0.0, res_mean = 0.0, res_sq = 0.0;
  for (int t = 0; t < t_len; ++t) {
    const double w = buffer.active().row(t).sum();
    sum += w * adv[t];
    sq += w * adv[t] * adv[t];
    count += w;
    r_mean += ret[t];
    r_sq += static_cast<double>(ret[t]) * ret[t];
    const double res = ret[t] - values[t];
    res_mean += res;
    res_sq += res * res;
  }
  stats.return_mean = static_cast<float>(r_mean / t_len);
  const double var_r = r_sq / t_len - (r_mean / t_len) * (r_mean / t_len);
  const double var_res = res_sq / t_len - (res_mean / t_len) * (res_mean / t_len);
  stats.explained_variance = var_r > 1e-12 ? static_cast<float>(1.0 - var_res / var_r) : 0.0f;
  const double adv_mean = count > 0 ? sum / count : 0.0;
  const double adv_std = count > 1 ? std::sqrt(std::max(sq / count - adv_mean * adv_mean, 0.0)) : 1.0;
  stats.advantage_mean = static_cast<float>(adv_mean);
  std::vector<float> adv_used(adv);
  if (config_.normalize_advantages) {
    for (float& a : adv_used) a = static_cast<float>((a - adv_mean) / (adv_std + 1e-8));
  }

  // 3. Epochs of minibatches of team steps (recurrent: of whole chunks). Minibatch mb holds the
  // steps order[bounds[mb] .. bounds[mb + 1]).
  const std::vector<std::pair<int, int>> chunks = rec ? MappoChunks(ends, t_len, config_.chunk_length)
                                                      : std::vector<std::pair<int, int>>{};
  const int units = rec ? static_cast<int>(chunks.size()) : t_len;
  const int num_mb = std::min(config_.num_minibatches, units);
  std::vector<int> perm(static_cast<std::size_t>(units)), order(static_cast<std::size_t>(t_len));
  std::vector<int> bounds(static_cast<std::size_t>(num_mb) + 1);
  nn::Matrix mb_states, mb_vold, mb_ret, mb_views, mb_u, mb_logp, mb_adv;
  int value_terms = 0, policy_terms = 0;
  double value_loss = 0.0, policy_loss = 0.0;
  for (int epoch = 0; epoch < config_.epochs; ++epoch) {
    if (noise && static_cast<int>(noise->permutations.size()) > epoch) {
      perm = noise->permutations[static_cast<std::size_t>(epoch)];
      COOPNAV_THROW_UNLESS(static_cast<int>(perm.size()) == units, "MappoLearner::Update: permutation of the wrong length");
    } else {
      for (int t = 0; t < units; ++t) perm[static_cast<std::size_t>(t)] = t;
      for (int t = units - 1; t > 0; --t) {  // Fisher-Yates
        const int j = static_cast<int>(update_rng_.UniformInt(static_cast<std::uint64_t>(t + 1)));
        std::swap(perm[static_cast<std::size_t>(t)], perm[static_cast<std::size_t>(j)]);
      }
    }
    if (!rec) {
      order = perm;
      for (int mb = 0; mb <= num_mb; ++mb) bounds[static_cast<std::size_t>(mb)] = static_cast<int>(static_cast<long>(t_len) * mb / num_mb);
    } else {
      // The chunks in shuffled order, split evenly by chunk count.
      int pos = 0, next_bound = 0;
      for (int c = 0; c < units; ++c) {
        while (next_bound <= num_mb && static_cast<long>(units) * next_bound / num_mb == c)
          bounds[static_cast<std::size_t>(next_bound++)] = pos;
        const auto [first, steps] = chunks[static_cast<std::size_t>(perm[static_cast<std::size_t>(c)])];
        for (int s = 0; s < steps; ++s) order[static_cast<std::size_t>(pos++)] = first + s;
      }
      while (next_bound <= num_mb) bounds[static_cast<std::size_t>(next_bound++)] = pos;
    }
    const bool last_epoch = epoch == config_.epochs - 1;
    double kl_sum = 0.0, clipped = 0.0, kl_count = 0.0;
    for (int mb = 0; mb < num_mb; ++mb) {
      const int begin = bounds[static_cast<std::size_t>(mb)];
      const int m = bounds[static_cast<std::size_t>(mb) + 1] - begin;
      // Value step.
      mb_states.resize(static_cast<Eigen::Index>(m) * kw, n * kObsDim);
      mb_vold.resize(m, 1);
      mb_ret.resize(m, 1);
      for (int r = 0; r < m; ++r) {
        const int t = order[static_cast<std::size_t>(begin + r)];
        mb_states.middleRows(static_cast<Eigen::Index>(r) * kw, kw) = state_input.middleRows(static_cast<Eigen::Index>(t) * kw, kw);
        mb_vold(r, 0) = values[t];
        mb_ret(r, 0) = ret[t];
      }
      if (vn) {
        // As the reference's cal_value_loss: the statistics take this minibatch's returns, then
        // the critic regresses the normalised returns; V_old is the critic's own (normalised) output.
        value_norm_.Update(mb_ret.data(), m);
        for (int r = 0; r < m; ++r) {
          const int t = order[static_cast<std::size_t>(begin + r)];
          mb_vold(r, 0) = v_old(t, 0);
          mb_ret(r, 0) = value_norm_.Normalize(ret[t]);
        }
      }
      tape_.Reset();
      const nn::Var states_in = tape_.Constant(mb_states);
      const nn::Var v = critic_.Forward(tape_, rec ? critic_lstm_.Forward(tape_, states_in, kw) : states_in);
      const nn::Var vloss = ClippedValueLoss(tape_, v, mb_vold, mb_ret, config_.value_clip);
      tape_.Backward(vloss * config_.value_coef);
      std::string refused = detail::GuardedStep(critic_adam_.get(), vloss.value()(0, 0), "critic", gradient_hook_);
      critic_adam_->ZeroGrad();
      if (!refused.empty()) return stop(refused);
      ++applied;
      value_loss += vloss.value()(0, 0);
      ++value_terms;
      // Policy step of every actor on its agents' active rows.
      for (int k = 0; k < num_actors(); ++k) {
        Actor& a = *actors_[static_cast<std::size_t>(k)];
        int rows = 0;
        for (int r = 0; r < m; ++r)
          for (int i = 0; i < n; ++i)
            if (actor_of(i) == k && buffer.active()(order[static_cast<std::size_t>(begin + r)], i) > 0.5f) ++rows;
        if (rows == 0) continue;
        mb_views.resize(static_cast<Eigen::Index>(rows) * kw, kMappoObsDim);
        mb_u.resize(rows, kActionDim);
        mb_logp.resize(rows, 1);
        mb_adv.resize(rows, 1);
        int row = 0;
        for (int r = 0; r < m; ++r) {
          const int t = order[static_cast<std::size_t>(begin + r)];
          for (int i = 0; i < n; ++i) {
            if (actor_of(i) != k || buffer.active()(t, i) <= 0.5f) continue;
            mb_views.middleRows(static_cast<Eigen::Index>(row) * kw, kw) = view_rows(t, i);
            mb_u.row(row) = buffer.raw_actions().block(t, i * kActionDim, 1, kActionDim);
            mb_logp(row, 0) = buffer.log_probs()(t, i);
            mb_adv(row, 0) = adv_used[static_cast<std::size_t>(t)];
            ++row;
          }
        }
        tape_.Reset();
        const nn::Var mu = ActorForward(a, mb_views);
        const nn::Var ls = nn::Clamp(tape_.Param(&a.log_std), config_.log_std_min, config_.log_std_max);
        const nn::Var logp = GaussianLogProb(tape_, mb_u, mu, ls);
        const nn::Var surrogate = ClippedSurrogateLoss(tape_, logp, mb_logp, mb_adv, config_.clip_ratio);
        // Entropy of the Gaussian: sum_j log sigma_j + A (1 + log 2 pi) / 2.
        const nn::Var entropy = nn::SumFeatures(ls) + 0.5f * kActionDim * (1.0f + kLog2Pi);
        const nn::Var loss = surrogate - entropy * config_.entropy_coef;
        tape_.Backward(loss);
        refused = detail::GuardedStep(a.adam.get(), loss.value()(0, 0), "actor" + std::to_string(k), gradient_hook_);
        a.adam->ZeroGrad();
        if (!refused.empty()) return stop(refused);
        ++applied;
        policy_loss += surrogate.value()(0, 0);
        ++policy_terms;
        if (last_epoch) {
          const nn::Matrix& lp = logp.value();
          for (int b = 0; b < rows; ++b) {
            const double d = static_cast<double>(mb_logp(b, 0)) - lp(b, 0);
            kl_sum += d;
            clipped += std::abs(std::exp(-d) - 1.0) > config_.clip_ratio;
            kl_count += 1.0;
          }
        }
      }
    }
    if (last_epoch && kl_count > 0) {
      stats.approx_kl = static_cast<float>(kl_sum / kl_count);
      stats.clip_fraction = static_cast<float>(clipped / kl_count);
    }
  }
  stats.value_loss = value_terms > 0 ? static_cast<float>(value_loss / value_terms) : 0.0f;
  stats.policy_loss = policy_terms > 0 ? static_cast<float>(policy_loss / policy_terms) : 0.0f;
  double ent = 0.0;
  for (int i = 0; i < n; ++i) {
    const Actor& a = *actors_[static_cast<std::size_t>(actor_of(i))];
    for (int j = 0; j < kActionDim; ++j)
      ent += std::clamp(a.log_std.value(0, j), config_.log_std_min, config_.log_std_max) + 0.5 * (1.0 + kLog2Pi);
  }
  stats.entropy = static_cast<float>(ent / n);
  ++updates_;
  return stats;
}

// ---- checkpoints --------------------------------------------------------------------------------

nn::TensorMap MappoLearner::StateTensors() const {
  nn::TensorMap out;
  auto merge = [&out](nn::TensorMap m) {
    for (auto& kv : m) out.emplace(kv.first, std::move(kv.second));
  };
  for (int k = 0; k < num_actors(); ++k) {
    const Actor& a = *actors_[static_cast<std::size_t>(k)];
    const std::string p = std::to_string(k);
    merge(nn::ModuleTensors(a.mlp, "actor" + p + "."));
    if (config_.recurrent) merge(nn::ModuleTensors(a.lstm, "actor_lstm" + p + "."));
    out["log_std" + p] = nn::Tensor{{kActionDim}, std::vector<float>(a.log_std.value.data(), a.log_std.value.data() + kActionDim)};
    merge(a.adam->StateTensors("actor_adam" + p + "."));
  }
  merge(nn::ModuleTensors(critic_, "critic."));
  if (config_.recurrent) merge(nn::ModuleTensors(critic_lstm_, "critic_lstm."));
  merge(critic_adam_->StateTensors("critic_adam."));
  out["act_rng"] = RngTensor(act_rng_);
  out["update_rng"] = RngTensor(update_rng_);
  out["updates"] = detail::PackU64({static_cast<std::uint64_t>(updates_)});
  if (config_.value_norm) value_norm_.SaveTensors("value_norm", &out);
  return out;
}

void MappoLearner::LoadStateTensors(const nn::TensorMap& tensors, const std::string& source) {
  const bool file_recurrent = tensors.count("critic_lstm.weight_ih_l0") != 0;
  COOPNAV_THROW_UNLESS(file_recurrent == config_.recurrent,
                       source << ": holds " << (file_recurrent ? "a recurrent" : "an MLP") << " MAPPO learner but this config has rl.recurrent "
                              << (config_.recurrent ? "on" : "off"));
  for (int k = 0; k < num_actors(); ++k) {
    Actor& a = *actors_[static_cast<std::size_t>(k)];
    const std::string p = std::to_string(k);
    nn::AssignModuleTensors(tensors, "actor" + p + ".", source, &a.mlp);
    if (config_.recurrent) nn::AssignModuleTensors(tensors, "actor_lstm" + p + ".", source, &a.lstm);
    const nn::Tensor& ls = detail::NeedTensor(tensors, "log_std" + p, source);
    COOPNAV_THROW_UNLESS(ls.data.size() == static_cast<std::size_t>(kActionDim),
                         source << ": log_std" << p << ": expected shape [" << kActionDim << "]");
    for (int j = 0; j < kActionDim; ++j) a.log_std.value(0, j) = ls.data[static_cast<std::size_t>(j)];
    a.log_std.MarkChanged();
    a.adam->LoadStateTensors(tensors, "actor_adam" + p + ".", source);
  }
  nn::AssignModuleTensors(tensors, "critic.", source, &critic_);
  if (config_.recurrent) nn::AssignModuleTensors(tensors, "critic_lstm.", source, &critic_lstm_);
  critic_adam_->LoadStateTensors(tensors, "critic_adam.", source);
  act_rng_.set_state(RngFromTensor(detail::NeedTensor(tensors, "act_rng", source), source, "act_rng"));
  update_rng_.set_state(RngFromTensor(detail::NeedTensor(tensors, "update_rng", source), source, "update_rng"));
  updates_ = static_cast<long>(detail::UnpackU64(detail::NeedTensor(tensors, "updates", source), 1, source + ": updates")[0]);
  if (config_.value_norm) {
    value_norm_.LoadTensors(tensors, "value_norm", source);
  } else {
    COOPNAV_THROW_UNLESS(tensors.count("value_norm") == 0,
                         source << ": holds value_norm statistics but this config has rl.value_norm off");
  }
}

void MappoLearner::Save(const std::string& path) const {
  nn::Metadata metadata{{"format", "coopnav.mappo.v1"},
                        {"num_agents", std::to_string(num_agents_)},
                        {"shared_actor", config_.shared_actor ? "1" : "0"}};
  // Only for recurrent learners, so MLP files stay byte-for-byte what they were.
  if (config_.recurrent) metadata["recurrent_window"] = std::to_string(config_.window);
  nn::SaveSafetensors(path, StateTensors(), metadata);
}

void MappoLearner::Load(const std::string& path) {
  const nn::SafetensorsContents c = nn::LoadSafetensors(path);
  const auto format = c.metadata.find("format");
  COOPNAV_THROW_UNLESS(format != c.metadata.end() && format->second == "coopnav.mappo.v1",
                       path << ": not a MAPPO learner file (metadata format must be coopnav.mappo.v1)");
  LoadStateTensors(c.tensors, path);
}

std::uint64_t MappoLearner::Hash() const { return detail::HashTensors(StateTensors()); }

}  // namespace coopnav
