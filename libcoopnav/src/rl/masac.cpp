#include "coopnav/rl/masac.hpp"

#include <cmath>
#include <thread>

#include "coopnav/core/error.hpp"
#include "coopnav/nn/isa.hpp"
#include "coopnav/nn/ops.hpp"
#include "coopnav/nn/safetensors.hpp"
#include "coopnav/obs/layout.hpp"
#include "rl/nonfinite.hpp"
#include "rl/tensor_io.hpp"

namespace coopnav {

struct MasacLearner::Agent {
  SquashedGaussianPolicy policy;
  SquashedGaussianPolicy averaged;  // Polyak average of `policy` (rl.actor_polyak > 0 only)
  std::unique_ptr<nn::Adam> adam;
  nn::Parameter log_alpha{1, 1, {1}};
  std::unique_ptr<nn::Adam> alpha_adam;
  Rng rng;
  nn::Tape tape;
  PolicyWorkspace ws;
  RlMatrix next_eps, eps, next_action, next_log_prob, state, left, right, act_out, last_gate;
  std::string nonfinite;  // what made this update's actor or temperature step refused ("" if none)
  std::string actor_step_name, alpha_step_name;  // "agent<i>.actor", "agent<i>.alpha" in messages
};

MasacLearner::MasacLearner(const MasacConfig& config, int num_agents, Rng& rng, const ObsLayout& layout)
    : config_(config), num_agents_(num_agents), layout_(layout) {
  config_.Validate();
  // The nn kernels are chosen now (coopnav/nn/isa.hpp), so a bad COOPNAV_ISA stops a run before
  // it writes anything rather than at its first network evaluation.
  nn::KernelIsa();
  COOPNAV_THROW_UNLESS(num_agents >= 1, "MasacLearner: num_agents: expected >= 1, got " << num_agents);
  const nn::MoeActorConfig actor_config = ActorNetworkConfig(config_, layout_.dim());
  nn::AdamConfig actor_adam;
  actor_adam.learning_rate = config_.actor_lr;
  actor_adam.max_grad_norm = config_.max_grad_norm;
  nn::AdamConfig alpha_adam;
  alpha_adam.learning_rate = config_.alpha_lr;
  for (int i = 0; i < num_agents; ++i) {
    auto agent = std::make_unique<Agent>();
    Rng init = rng.Fork(static_cast<std::uint64_t>(10 + i));
    agent->policy = SquashedGaussianPolicy(actor_config, init);
    if (AveragesActor()) agent->averaged = agent->policy;
    agent->adam = std::make_unique<nn::Adam>(agent->policy.network().NamedParameters(), actor_adam);
    agent->log_alpha.value(0, 0) = std::log(config_.initial_alpha);
    agent->log_alpha.MarkChanged();
    agent->log_alpha.grad.setZero();
    agent->alpha_adam = std::make_unique<nn::Adam>(
        std::vector<nn::NamedParameter>{{"log_alpha", &agent->log_alpha}}, alpha_adam);
    agent->rng = rng.Fork(static_cast<std::uint64_t>(1000 + i));
    agent->actor_step_name = "agent" + std::to_string(i) + ".actor";
    agent->alpha_step_name = "agent" + std::to_string(i) + ".alpha";
    agents_.push_back(std::move(agent));
  }
  Rng critic_init = rng.Fork(2);
  critic_ = TwinCritic(num_agents * layout_.dim(), num_agents * kActionDim, config_.critic_hidden, critic_init);
  critic_target_ = critic_;
  nn::AdamConfig critic_adam;
  critic_adam.learning_rate = config_.critic_lr;
  critic_adam.max_grad_norm = config_.max_grad_norm;
  critic_adam_ = std::make_unique<nn::Adam>(critic_.NamedParameters(), critic_adam);
}

void MasacLearner::set_learning_rate_scale(float scale) {
  COOPNAV_THROW_UNLESS(std::isfinite(scale) && scale > 0.0f,
                       "MasacLearner: learning-rate scale: expected a positive finite number, got " << scale);
  lr_scale_ = scale;
  for (auto& a : agents_) {
    a->adam->set_learning_rate(config_.actor_lr * scale);
    a->alpha_adam->set_learning_rate(config_.alpha_lr * scale);
  }
  critic_adam_->set_learning_rate(config_.critic_lr * scale);
}

MasacLearner::~MasacLearner() = default;

SquashedGaussianPolicy& MasacLearner::policy(int agent) {
  COOPNAV_THROW_UNLESS(agent >= 0 && agent < num_agents_, "MasacLearner: no agent " << agent);
  return agents_[static_cast<std::size_t>(agent)]->policy;
}
float MasacLearner::log_alpha(int agent) const { return agents_.at(static_cast<std::size_t>(agent))->log_alpha.value(0, 0); }
float MasacLearner::alpha(int agent) const { return std::exp(log_alpha(agent)); }

template <typename F>
void MasacLearner::ForEachAgent(F&& f) {
  const int threads = std::min(config_.threads, num_agents_);
  if (threads <= 1) {
    for (int i = 0; i < num_agents_; ++i) f(i);
    return;
  }
  // Agent i runs on worker i % threads; results do not depend on the assignment.
  std::vector<std::thread> workers;
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(threads));
  workers.reserve(static_cast<std::size_t>(threads - 1));
  auto run = [&](int w) {
    try {
      for (int i = w; i < num_agents_; i += threads) f(i);
    } catch (...) {
      errors[static_cast<std::size_t>(w)] = std::current_exception();
    }
  };
  for (int w = 1; w < threads; ++w) workers.emplace_back(run, w);
  run(0);
  for (auto& t : workers) t.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

void MasacLearner::NextActions(int i, const ReplayBatch& batch, const UpdateNoise* noise) {
  Agent& a = *agents_[static_cast<std::size_t>(i)];
  const int b = batch.batch_size();
  const RlMatrix* eps = &a.next_eps;
  if (noise && !noise->next_eps.empty()) {
    eps = &noise->next_eps.at(static_cast<std::size_t>(i));
  } else {
    FillNormal(a.rng, b, kActionDim, &a.next_eps);
  }
  a.policy.Act(batch.next_windows[static_cast<std::size_t>(i)], *eps, &a.next_action, &a.next_log_prob, &a.ws);
}

void MasacLearner::ActorStep(int i, const ReplayBatch& batch, const BcBatch* bc, const UpdateNoise* noise,
                             UpdateStats* stats) {
  using namespace nn;
  Agent& a = *agents_[static_cast<std::size_t>(i)];
  const int b = batch.batch_size();
  const RlMatrix* eps = &a.eps;
  if (noise && !noise->eps.empty()) {
    eps = &noise->eps.at(static_cast<std::size_t>(i));
  } else {
    FillNormal(a.rng, b, kActionDim, &a.eps);
  }
  Tape& tape = a.tape;
  tape.Reset();
  // The replay and cloning windows go through one forward pass (PolicySample::clone_action).
  const bool cloning = bc && !bc->empty(i);
  const std::size_t k = static_cast<std::size_t>(i);
  const PolicySample s = a.policy.Sample(tape, batch.windows[k], *eps, cloning ? &bc->windows[k] : nullptr);
  std::vector<Var> parts;
  parts.reserve(4);
  parts.push_back(tape.Constant(batch.state));
  if (i > 0) {
    a.left = batch.actions.leftCols(i * kActionDim);
    parts.push_back(tape.Constant(a.left));
  }
  parts.push_back(s.action);
  const int right_cols = (num_agents_ - 1 - i) * kActionDim;
  if (right_cols > 0) {
    a.right = batch.actions.rightCols(right_cols);
    parts.push_back(tape.Constant(a.right));
  }
  // The critic as step 2 left it, frozen: only d Q / d action is needed, not its own gradients.
  const TwinQ q = critic_.Forward(tape, Concat(parts), nn::ParamUse::kFrozen);
  const float alpha = std::exp(a.log_alpha.value(0, 0));
  Var loss = Mean(Sub(ScaleShift(s.log_prob, alpha, 0.0f), Minimum(q.q1, q.q2)));
  float bc_value = 0.0f;
  if (cloning) {
    const Var bc_loss = Sum(
        Mul(SumFeatures(Square(Sub(s.clone_action, tape.Constant(bc->actions[k])))), tape.Constant(bc->weights[k])));
    bc_value = bc_loss.value()(0, 0);
    loss = Add(loss, ScaleShift(bc_loss, bc->beta, 0.0f));
  }
  tape.Backward(loss);
  a.nonfinite = coopnav::detail::GuardedStep(a.adam.get(), loss.value()(0, 0), a.actor_step_name, gradient_hook_);
  a.adam->ZeroGrad();
  if (a.nonfinite.empty() && AveragesActor())
    nn::PolyakUpdate(a.policy.network(), config_.actor_polyak, &a.averaged.network());
  // Temperature (log pi detached): d/d log_alpha of -log_alpha (log pi + H) averaged.
  const float lp_mean = s.log_prob.value().mean();
  a.log_alpha.grad(0, 0) = -(lp_mean + config_.target_entropy);
  // A refused actor step refuses the agent's temperature step too.
  if (a.nonfinite.empty()) a.nonfinite = coopnav::detail::GuardedStep(a.alpha_adam.get(), lp_mean, a.alpha_step_name, gradient_hook_);
  a.alpha_adam->ZeroGrad();

  stats->actor_loss[static_cast<std::size_t>(i)] = loss.value()(0, 0);
  stats->bc_loss[static_cast<std::size_t>(i)] = bc_value;
  stats->log_prob_mean[static_cast<std::size_t>(i)] = lp_mean;
  const RlMatrix& g = s.gate.value();
  auto& gm = stats->gate_mean[static_cast<std::size_t>(i)];
  gm.resize(static_cast<std::size_t>(g.cols()));
  for (Index c = 0; c < g.cols(); ++c) gm[static_cast<std::size_t>(c)] = g.col(c).mean();
}

namespace {
// The first NaN/Inf among the update's inputs, described; "" when all are finite.
std::string NonFiniteInput(const ReplayBatch& batch, const BcBatch* bc, const UpdateNoise* noise, int window,
                           const ObsLayout& obs) {
  using detail::Layout;
  std::string what;
  // The label is built only for a tensor that holds a non-finite value: a clean update allocates nothing.
  auto check = [&](const RlMatrix& m, const auto& label, Layout layout) {
    if (what.empty() && !detail::AllFinite(m)) what = detail::DescribeNonFinite(m, label(), layout, window, obs);
  };
  auto of_agent = [](const char* name, std::size_t i) {
    return [name, i] { return std::string(name) + " of agent " + std::to_string(i); };
  };
  auto named = [](const char* name) { return [name] { return std::string(name); }; };
  for (std::size_t i = 0; i < batch.windows.size(); ++i) {
    check(batch.windows[i], of_agent("batch.windows", i), Layout::kWindows);
    check(batch.next_windows[i], of_agent("batch.next_windows", i), Layout::kWindows);
  }
  check(batch.state, named("batch.state"), Layout::kJointObs);
  check(batch.next_state, named("batch.next_state"), Layout::kJointObs);
  check(batch.actions, named("batch.actions"), Layout::kJointActions);
  check(batch.reward, named("batch.reward"), Layout::kPlain);
  check(batch.done, named("batch.done"), Layout::kPlain);
  if (bc) {
    for (std::size_t i = 0; i < bc->actions.size(); ++i) {
      check(bc->windows[i], of_agent("bc.windows", i), Layout::kWindows);
      check(bc->actions[i], of_agent("bc.actions", i), Layout::kPlain);
      check(bc->weights[i], of_agent("bc.weights", i), Layout::kPlain);
    }
    if (what.empty() && !std::isfinite(bc->beta)) what = "bc.beta = " + std::to_string(bc->beta);
  }
  if (noise) {
    for (std::size_t i = 0; i < noise->next_eps.size(); ++i) check(noise->next_eps[i], of_agent("noise.next_eps", i), Layout::kPlain);
    for (std::size_t i = 0; i < noise->eps.size(); ++i) check(noise->eps[i], of_agent("noise.eps", i), Layout::kPlain);
  }
  return what;
}
}  // namespace

UpdateStats MasacLearner::Update(const ReplayBatch& batch, const BcBatch* bc, const UpdateNoise* noise) {
  using namespace nn;
  const int b = batch.batch_size();
  COOPNAV_THROW_UNLESS(b > 0 && static_cast<int>(batch.windows.size()) == num_agents_ &&
                           batch.state.cols() == num_agents_ * layout_.dim() &&
                           batch.actions.cols() == num_agents_ * kActionDim,
                       "MasacLearner::Update: the batch does not match " << num_agents_ << " agents");
  UpdateStats stats;
  stats.actor_loss.assign(static_cast<std::size_t>(num_agents_), 0.0f);
  stats.bc_loss = stats.log_prob_mean = stats.alpha = stats.actor_loss;
  stats.gate_mean.resize(static_cast<std::size_t>(num_agents_));
  // Non-finite inputs: the update is skipped before anything (parameters, moments, RNG streams)
  // changes.
  stats.nonfinite = NonFiniteInput(batch, bc, noise, config_.window, layout_);
  if (!stats.nonfinite.empty()) {
    stats.skipped = true;
    return stats;
  }

  // 1. a' ~ pi(o') from the current actors.
  ForEachAgent([&](int i) { NextActions(i, batch, noise); });

  // 2. Critic.
  const int sd = num_agents_ * layout_.dim(), ad = num_agents_ * kActionDim;
  EnsureShape(&next_input_, b, sd + ad);
  next_input_.leftCols(sd) = batch.next_state;
  EnsureShape(&target_, b, 1);
  target_.setZero();
  for (int i = 0; i < num_agents_; ++i) {
    const Agent& a = *agents_[static_cast<std::size_t>(i)];
    next_input_.block(0, sd + i * kActionDim, b, kActionDim) = a.next_action;
    target_ -= std::exp(a.log_alpha.value(0, 0)) * a.next_log_prob;
  }
  critic_target_.InferMin(next_input_, &q_next_);
  target_ = batch.reward.array() + config_.gamma * (1.0f - batch.done.array()) * (q_next_ + target_).array();
  EnsureShape(&critic_input_, b, sd + ad);
  critic_input_.leftCols(sd) = batch.state;
  critic_input_.rightCols(ad) = batch.actions;
  critic_tape_.Reset();
  const TwinQ q = critic_.Forward(critic_tape_, critic_tape_.Constant(critic_input_));
  const Var y = critic_tape_.Constant(target_);
  const Var critic_loss = Add(Mean(Square(Sub(q.q1, y))), Mean(Square(Sub(q.q2, y))));
  critic_tape_.Backward(critic_loss);
  stats.nonfinite = coopnav::detail::GuardedStep(critic_adam_.get(), critic_loss.value()(0, 0), "critic", gradient_hook_);
  critic_adam_->ZeroGrad();
  stats.critic_loss = critic_loss.value()(0, 0);
  stats.q_mean = q.q1.value().mean();
  stats.target_mean = target_.mean();
  if (!stats.nonfinite.empty()) {  // nothing applied yet: skip the whole update
    stats.skipped = true;
    return stats;
  }

  // 3. Actors and temperatures, against the updated critic.
  ForEachAgent([&](int i) { ActorStep(i, batch, bc, noise, &stats); });
  for (int i = 0; i < num_agents_; ++i) stats.alpha[static_cast<std::size_t>(i)] = alpha(i);
  for (const auto& a : agents_) {
    if (a->nonfinite.empty()) continue;
    stats.nonfinite += (stats.nonfinite.empty() ? "" : "; ") + a->nonfinite;
  }

  // 4. Target.
  PolyakUpdate(critic_, config_.tau, &critic_target_);
  return stats;
}

void MasacLearner::Act(const std::vector<RlMatrix>& windows, bool deterministic, RlMatrix* actions) {
  COOPNAV_THROW_UNLESS(static_cast<int>(windows.size()) == num_agents_,
                       "MasacLearner::Act: expected " << num_agents_ << " windows, got " << windows.size());
  for (int i = 0; i < num_agents_; ++i) {
    Agent& a = *agents_[static_cast<std::size_t>(i)];
    const RlMatrix& w = windows[static_cast<std::size_t>(i)];
    const Eigen::Index rows = w.rows() / config_.window;
    COOPNAV_THROW_UNLESS(rows == 1 || num_agents_ == 1, "MasacLearner::Act: batched windows need one agent");
    if (deterministic) {
      (AveragesActor() ? a.averaged : a.policy).ActDeterministic(w, &a.act_out, &a.ws);
    } else {
      FillNormal(a.rng, rows, kActionDim, &a.eps);
      a.policy.Act(w, a.eps, &a.act_out, nullptr, &a.ws);
    }
    a.last_gate = a.ws.actor.gate;
    if (rows == 1) {
      if (i == 0) EnsureShape(actions, num_agents_, kActionDim);
      actions->row(i) = a.act_out.row(0);
    } else {
      *actions = a.act_out;
    }
  }
}

const RlMatrix& MasacLearner::last_gate(int agent) const { return agents_.at(static_cast<std::size_t>(agent))->last_gate; }

// ---- checkpoints ----------------------------------------------------------------------------
namespace {
nn::Tensor RngTensor(const Rng& rng) {
  return detail::PackU64(std::vector<std::uint64_t>(rng.state().begin(), rng.state().end()));
}
Rng::State RngFromTensor(const nn::Tensor& t, const std::string& source, const std::string& name) {
  const std::vector<std::uint64_t> w = detail::UnpackU64(t, 4, source + ": " + name);
  return Rng::State{w[0], w[1], w[2], w[3]};
}
const nn::Tensor& Need(const nn::TensorMap& m, const std::string& name, const std::string& source) {
  return detail::NeedTensor(m, name, source);
}
}  // namespace

nn::TensorMap MasacLearner::StateTensors() const {
  nn::TensorMap out;
  auto merge = [&out](nn::TensorMap m) {
    for (auto& kv : m) out.emplace(kv.first, std::move(kv.second));
  };
  for (int i = 0; i < num_agents_; ++i) {
    const Agent& a = *agents_[static_cast<std::size_t>(i)];
    const std::string p = "agent" + std::to_string(i) + ".";
    merge(nn::ModuleTensors(a.policy.network(), p + "actor."));
    if (AveragesActor()) merge(nn::ModuleTensors(a.averaged.network(), p + "actor_avg."));
    merge(a.adam->StateTensors(p + "actor_adam."));
    out[p + "log_alpha"] = nn::Tensor{{1}, {a.log_alpha.value(0, 0)}};
    merge(a.alpha_adam->StateTensors(p + "alpha_adam."));
    out[p + "rng"] = RngTensor(a.rng);
  }
  merge(nn::ModuleTensors(critic_, "critic."));
  merge(nn::ModuleTensors(critic_target_, "critic_target."));
  merge(critic_adam_->StateTensors("critic_adam."));
  return out;
}

void MasacLearner::LoadStateTensors(const nn::TensorMap& tensors, const std::string& source) {
  for (int i = 0; i < num_agents_; ++i) {
    Agent& a = *agents_[static_cast<std::size_t>(i)];
    const std::string p = "agent" + std::to_string(i) + ".";
    nn::AssignModuleTensors(tensors, p + "actor.", source, &a.policy.network());
    if (AveragesActor()) nn::AssignModuleTensors(tensors, p + "actor_avg.", source, &a.averaged.network());
    a.adam->LoadStateTensors(tensors, p + "actor_adam.", source);
    const nn::Tensor& la = Need(tensors, p + "log_alpha", source);
    COOPNAV_THROW_UNLESS(la.data.size() == 1, source << ": " << p << "log_alpha: expected shape [1]");
    a.log_alpha.value(0, 0) = la.data[0];
    a.log_alpha.MarkChanged();
    a.alpha_adam->LoadStateTensors(tensors, p + "alpha_adam.", source);
    a.rng.set_state(RngFromTensor(Need(tensors, p + "rng", source), source, p + "rng"));
  }
  nn::AssignModuleTensors(tensors, "critic.", source, &critic_);
  nn::AssignModuleTensors(tensors, "critic_target.", source, &critic_target_);
  critic_adam_->LoadStateTensors(tensors, "critic_adam.", source);
}

void RecordObsLayout(const ObsLayout& layout, nn::Metadata* metadata) {
  if (!layout.is_paper()) (*metadata)["obs_layout"] = layout.Describe();
}

void CheckObsLayout(const nn::Metadata& metadata, const ObsLayout& layout, const std::string& source) {
  const auto recorded = metadata.find("obs_layout");
  const std::string file = recorded == metadata.end() ? ObsLayout::Paper().Describe() : recorded->second;
  COOPNAV_THROW_UNLESS(file == layout.Describe(), source << ": trained on the observation layout " << file
                                                         << ", but this config's layout is " << layout.Describe()
                                                         << " (a policy reads only the observation it was trained on)");
}

void MasacLearner::Save(const std::string& path) const {
  nn::Metadata metadata{{"format", "coopnav.masac.v1"}, {"num_agents", std::to_string(num_agents_)}};
  RecordObsLayout(layout_, &metadata);
  nn::SaveSafetensors(path, StateTensors(), metadata);
}

void MasacLearner::Load(const std::string& path) {
  const nn::SafetensorsContents c = nn::LoadSafetensors(path);
  CheckObsLayout(c.metadata, layout_, path);
  LoadStateTensors(c.tensors, path);
}

}  // namespace coopnav
