#include "coopnav/rl/policy.hpp"

#include <cmath>

#include "coopnav/core/error.hpp"
#include "coopnav/nn/ops.hpp"
#include "coopnav/obs/layout.hpp"
#include "coopnav/rl/replay_buffer.hpp"

namespace coopnav {
namespace {
constexpr float kHalfLog2Pi = 0.918938533204672742f;
constexpr float kLog2 = 0.693147180559945309f;

float SoftplusScalar(float x) { return x > 0.0f ? x + std::log1p(std::exp(-x)) : std::log1p(std::exp(x)); }
}  // namespace

nn::MoeActorConfig ActorNetworkConfig(const MasacConfig& config, int obs_dim) {
  nn::MoeActorConfig c;
  c.obs_dim = obs_dim;
  c.window = config.window;
  c.hidden = config.hidden;
  c.omega_dim = kObsOmegaSize;
  c.num_experts = config.moe ? config.num_experts : 1;
  c.action_dim = kActionDim;
  c.use_moe = config.moe;
  return c;
}

SquashedGaussianPolicy::SquashedGaussianPolicy(const nn::MoeActorConfig& config, Rng& rng) : network_(config, rng) {
  COOPNAV_THROW_UNLESS(config.obs_dim >= kObsOmegaBegin + kObsOmegaSize && config.omega_dim == kObsOmegaSize,
                       "SquashedGaussianPolicy: expected obs_dim >= 33 and omega_dim 4, got " << config.obs_dim << ", "
                                                                                             << config.omega_dim);
}

void SquashedGaussianPolicy::ExtractOmega(const nn::Matrix& windows, nn::Matrix* omega) const {
  const Eigen::Index k = network_.config().window;
  COOPNAV_THROW_UNLESS(windows.rows() % k == 0 && windows.cols() == network_.config().obs_dim,
                       "SquashedGaussianPolicy: expected windows of (B*" << k << ") x " << network_.config().obs_dim
                                                                         << ", got " << windows.rows() << " x "
                                                                         << windows.cols());
  const Eigen::Index b = windows.rows() / k;
  EnsureShape(omega, b, kObsOmegaSize);
  for (Eigen::Index i = 0; i < b; ++i) omega->row(i) = windows.block(i * k + k - 1, kObsOmegaBegin, 1, kObsOmegaSize);
}

PolicySample SquashedGaussianPolicy::Sample(nn::Tape& tape, const nn::Matrix& windows, const nn::Matrix& eps,
                                            const nn::Matrix* clone_windows) {
  using namespace nn;
  const Index k = network_.config().window;
  const Index b = windows.rows() / k;
  COOPNAV_THROW_UNLESS(eps.rows() == b && windows.rows() == b * k && eps.cols() == network_.config().action_dim,
                       "SquashedGaussianPolicy::Sample: expected eps of " << b << " x " << network_.config().action_dim
                                                                          << ", got " << eps.rows() << " x "
                                                                          << eps.cols());
  const Matrix* input = &windows;
  if (clone_windows) {
    COOPNAV_THROW_UNLESS(clone_windows->rows() > 0 && clone_windows->cols() == windows.cols(),
                         "SquashedGaussianPolicy::Sample: expected cloning windows of (M*" << k << ") x "
                                                                                            << windows.cols() << ", got "
                                                                                            << clone_windows->rows()
                                                                                            << " x "
                                                                                            << clone_windows->cols());
    EnsureShape(&stacked_scratch_, windows.rows() + clone_windows->rows(), windows.cols());
    stacked_scratch_.topRows(windows.rows()) = windows;
    stacked_scratch_.bottomRows(clone_windows->rows()) = *clone_windows;
    input = &stacked_scratch_;
  }
  ExtractOmega(*input, &omega_scratch_);
  ActorOutput out = network_.Forward(tape, tape.Constant(*input), tape.Constant(omega_scratch_));
  PolicySample s;
  if (clone_windows) {
    const Index m = omega_scratch_.rows() - b;
    s.clone_action = Tanh(SliceRows(out.mu, b, m));
    out.mu = SliceRows(out.mu, 0, b);
    out.log_sigma = SliceRows(out.log_sigma, 0, b);
    out.gate = SliceRows(out.gate, 0, b);
  }
  const Var u = GaussianSample(out.mu, out.log_sigma, eps);
  s.action = Tanh(u);
  s.deterministic_action = Tanh(out.mu);
  s.gate = out.gate;
  // Gaussian part: (u - mu) / sigma = eps exactly, so its square is a constant of the sample.
  Matrix gauss_const(eps.rows(), 1);
  gauss_const = (-0.5f * eps.array().square()).rowwise().sum() - kHalfLog2Pi * static_cast<float>(eps.cols());
  const Var log_normal = Add(SumFeatures(-out.log_sigma), tape.Constant(gauss_const));
  // log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u))
  const Var log_det = SumFeatures(ScaleShift(u + Softplus(ScaleShift(u, -2.0f, 0.0f)), -2.0f, 2.0f * kLog2));
  s.log_prob = Sub(log_normal, log_det);
  return s;
}

nn::Var SquashedGaussianPolicy::DeterministicAction(nn::Tape& tape, const nn::Matrix& windows, nn::Var* gate) {
  ExtractOmega(windows, &omega_scratch_);
  const nn::ActorOutput out = network_.Forward(tape, tape.Constant(windows), tape.Constant(omega_scratch_));
  if (gate) *gate = out.gate;
  return nn::Tanh(out.mu);
}

void SquashedGaussianPolicy::Act(const nn::Matrix& windows, const nn::Matrix& eps, nn::Matrix* action,
                                 nn::Matrix* log_prob, PolicyWorkspace* ws) const {
  ExtractOmega(windows, &ws->omega);
  network_.Infer(windows, ws->omega, &ws->actor);
  const nn::Matrix& mu = ws->actor.mu;
  const nn::Matrix& ls = ws->actor.log_sigma;
  COOPNAV_THROW_UNLESS(eps.rows() == mu.rows() && eps.cols() == mu.cols(),
                       "SquashedGaussianPolicy::Act: expected eps of " << mu.rows() << " x " << mu.cols() << ", got "
                                                                       << eps.rows() << " x " << eps.cols());
  EnsureShape(&ws->u, mu.rows(), mu.cols());
  ws->u = mu.array() + ls.array().exp() * eps.array();
  if (action) {
    EnsureShape(action, mu.rows(), mu.cols());
    *action = ws->u.array().tanh();
  }
  if (log_prob) {
    EnsureShape(log_prob, mu.rows(), 1);
    for (Eigen::Index b = 0; b < mu.rows(); ++b) {
      float lp = 0.0f;
      for (Eigen::Index j = 0; j < mu.cols(); ++j) {
        const float u = ws->u(b, j);
        lp += -0.5f * eps(b, j) * eps(b, j) - ls(b, j) - kHalfLog2Pi;
        lp -= 2.0f * (kLog2 - u - SoftplusScalar(-2.0f * u));
      }
      (*log_prob)(b, 0) = lp;
    }
  }
}

void SquashedGaussianPolicy::ActDeterministic(const nn::Matrix& windows, nn::Matrix* action,
                                              PolicyWorkspace* ws) const {
  ExtractOmega(windows, &ws->omega);
  network_.Infer(windows, ws->omega, &ws->actor);
  EnsureShape(action, ws->actor.mu.rows(), ws->actor.mu.cols());
  *action = ws->actor.mu.array().tanh();
}

void FillNormal(Rng& rng, Eigen::Index rows, Eigen::Index cols, nn::Matrix* eps) {
  EnsureShape(eps, rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r)
    for (Eigen::Index c = 0; c < cols; ++c) (*eps)(r, c) = static_cast<float>(rng.Normal());
}

}  // namespace coopnav
