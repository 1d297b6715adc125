#include "nn/eigen_config.hpp"  // first: configures Eigen

#include "coopnav/nn/moe_actor.hpp"

#include "coopnav/core/error.hpp"
#include "coopnav/nn/ops.hpp"
#include "nn/kernels.hpp"

namespace coopnav::nn {

void MoeActorConfig::Validate() const {
  COOPNAV_THROW_UNLESS(obs_dim > 0, "MoeActorConfig: obs_dim must be positive, got " << obs_dim);
  COOPNAV_THROW_UNLESS(window > 0, "MoeActorConfig: window must be positive, got " << window);
  COOPNAV_THROW_UNLESS(hidden > 0, "MoeActorConfig: hidden must be positive, got " << hidden);
  COOPNAV_THROW_UNLESS(omega_dim > 0, "MoeActorConfig: omega_dim must be positive, got " << omega_dim);
  COOPNAV_THROW_UNLESS(num_experts > 0, "MoeActorConfig: num_experts must be positive, got " << num_experts);
  COOPNAV_THROW_UNLESS(action_dim > 0, "MoeActorConfig: action_dim must be positive, got " << action_dim);
  COOPNAV_THROW_UNLESS(log_sigma_min <= log_sigma_max, "MoeActorConfig: log_sigma_min " << log_sigma_min
                                                           << " is above log_sigma_max " << log_sigma_max);
}

MoeActor::MoeActor(const MoeActorConfig& config, Rng& rng) : config_(config) {
  config_.Validate();
  // Construction order = registry order = order of the torch module's attributes.
  proj_ = Linear(config_.obs_dim, config_.hidden, rng);
  lstm_ = Lstm(config_.hidden, config_.hidden, rng);
  fc_ = Linear(config_.hidden, config_.hidden, rng);
  if (config_.use_moe) gate_ = Mlp({config_.omega_dim, config_.hidden, config_.num_experts}, rng);
  const Index heads = config_.use_moe ? config_.num_experts : 1;
  for (Index k = 0; k < heads; ++k) {
    ExpertHead head;
    head.mu = Linear(config_.hidden, config_.action_dim, rng);
    head.log_sigma = Linear(config_.hidden, config_.action_dim, rng);
    experts_.push_back(std::move(head));
  }
}

void MoeActor::CheckInputs(Index window_rows, Index window_cols, Index omega_rows, Index omega_cols) const {
  COOPNAV_THROW_UNLESS(window_cols == config_.obs_dim && window_rows > 0 && window_rows % config_.window == 0,
                       "nn::MoeActor: window is " << window_rows << "x" << window_cols << ", expected (batch*"
                                                  << config_.window << ") x " << config_.obs_dim);
  COOPNAV_THROW_UNLESS(omega_rows == window_rows / config_.window && omega_cols == config_.omega_dim,
                       "nn::MoeActor: omega is " << omega_rows << "x" << omega_cols << ", expected "
                                                 << window_rows / config_.window << "x" << config_.omega_dim);
}

ActorOutput MoeActor::Forward(Tape& tape, Var window, Var omega) {
  CheckInputs(window.rows(), window.cols(), omega.rows(), omega.cols());
  const Index batch = omega.rows();
  const Var p = Relu(proj_.Forward(tape, window));
  const Var h = Relu(fc_.Forward(tape, lstm_.Forward(tape, p, config_.window)));
  ActorOutput out;
  if (!config_.use_moe) {
    out.mu = experts_[0].mu.Forward(tape, h);
    out.log_sigma = Clamp(experts_[0].log_sigma.Forward(tape, h), config_.log_sigma_min, config_.log_sigma_max);
    out.gate = tape.Filled(batch, 1, 1.0f);
    return out;
  }
  out.gate = Softmax(gate_.Forward(tape, omega));
  Var mu, log_sigma;
  for (std::size_t k = 0; k < experts_.size(); ++k) {
    const Var g = Slice(out.gate, static_cast<Index>(k), 1);
    const Var mu_k = Mul(g, experts_[k].mu.Forward(tape, h));
    const Var ls_k = Mul(g, experts_[k].log_sigma.Forward(tape, h));
    mu = k == 0 ? mu_k : Add(mu, mu_k);
    log_sigma = k == 0 ? ls_k : Add(log_sigma, ls_k);
  }
  out.mu = mu;
  out.log_sigma = Clamp(log_sigma, config_.log_sigma_min, config_.log_sigma_max);
  return out;
}

void MoeActor::Infer(const Matrix& window, const Matrix& omega, ActorWorkspace* ws) const {
  CheckInputs(window.rows(), window.cols(), omega.rows(), omega.cols());
  const Index batch = omega.rows();
  // The same kernels and the same order of operations as Forward, so the two agree to rounding.
  proj_.Infer(window, &ws->proj);
  detail::ReluInPlace(&ws->proj);
  const Matrix& h_lstm = lstm_.Infer(ws->proj, config_.window, &ws->lstm);
  fc_.Infer(h_lstm, &ws->h);
  detail::ReluInPlace(&ws->h);
  const float lo = config_.log_sigma_min, hi = config_.log_sigma_max;
  if (!config_.use_moe) {
    experts_[0].mu.Infer(ws->h, &ws->mu);
    experts_[0].log_sigma.Infer(ws->h, &ws->log_sigma);
    ws->log_sigma.array() = ws->log_sigma.array().max(lo).min(hi);
    ws->gate.setOnes(batch, 1);
    return;
  }
  const auto& gate_layers = gate_.layers();
  gate_layers[0].Infer(omega, &ws->gate_hidden);
  detail::ReluInPlace(&ws->gate_hidden);
  gate_layers[1].Infer(ws->gate_hidden, &ws->gate_logits);
  detail::SoftmaxRows(ws->gate_logits, &ws->gate);
  ws->mu.resize(batch, config_.action_dim);
  ws->log_sigma.resize(batch, config_.action_dim);
  for (std::size_t k = 0; k < experts_.size(); ++k) {
    const auto g = ws->gate.col(static_cast<Index>(k)).array();
    experts_[k].mu.Infer(ws->h, &ws->head);
    if (k == 0) {
      ws->mu.array() = ws->head.array().colwise() * g;
    } else {
      ws->mu.array() += ws->head.array().colwise() * g;
    }
    experts_[k].log_sigma.Infer(ws->h, &ws->head);
    if (k == 0) {
      ws->log_sigma.array() = ws->head.array().colwise() * g;
    } else {
      ws->log_sigma.array() += ws->head.array().colwise() * g;
    }
  }
  ws->log_sigma.array() = ws->log_sigma.array().max(lo).min(hi);
}

void MoeActor::CollectParameters(const std::string& prefix, std::vector<NamedParameter>* out) {
  proj_.CollectParameters(prefix + "proj.", out);
  lstm_.CollectParameters(prefix + "lstm.", out);
  fc_.CollectParameters(prefix + "fc.", out);
  if (config_.use_moe) gate_.CollectParameters(prefix + "gate.", out);
  for (std::size_t k = 0; k < experts_.size(); ++k) {
    const std::string head = prefix + "experts." + std::to_string(k) + ".";
    experts_[k].mu.CollectParameters(head + "mu.", out);
    experts_[k].log_sigma.CollectParameters(head + "log_sigma.", out);
  }
}

}  // namespace coopnav::nn
