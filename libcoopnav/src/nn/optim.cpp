#include "nn/eigen_config.hpp"  // first: configures Eigen

#include "coopnav/nn/optim.hpp"

#include <cmath>

#include "coopnav/core/error.hpp"

namespace coopnav::nn {

void AdamConfig::Validate() const {
  COOPNAV_THROW_UNLESS(learning_rate >= 0.0f && std::isfinite(learning_rate),
                       "AdamConfig: learning_rate must be finite and non-negative, got " << learning_rate);
  COOPNAV_THROW_UNLESS(beta1 >= 0.0f && beta1 < 1.0f, "AdamConfig: beta1 must be in [0, 1), got " << beta1);
  COOPNAV_THROW_UNLESS(beta2 >= 0.0f && beta2 < 1.0f, "AdamConfig: beta2 must be in [0, 1), got " << beta2);
  COOPNAV_THROW_UNLESS(epsilon > 0.0f, "AdamConfig: epsilon must be positive, got " << epsilon);
  COOPNAV_THROW_UNLESS(std::isfinite(max_grad_norm), "AdamConfig: max_grad_norm must be finite, got " << max_grad_norm);
}

Adam::Adam(std::vector<NamedParameter> parameters, const AdamConfig& config)
    : parameters_(std::move(parameters)), config_(config) {
  config_.Validate();
  for (const auto& p : parameters_) {
    COOPNAV_THROW_UNLESS(p.parameter != nullptr, "nn::Adam: parameter \"" << p.name << "\" is null");
    exp_avg_.push_back(Matrix::Zero(p.parameter->value.rows(), p.parameter->value.cols()));
    exp_avg_sq_.push_back(Matrix::Zero(p.parameter->value.rows(), p.parameter->value.cols()));
  }
}

float GradientNorm(const std::vector<Parameter*>& parameters) {
  double sq = 0.0;
  for (const Parameter* p : parameters) sq += static_cast<double>(p->grad.squaredNorm());
  return static_cast<float>(std::sqrt(sq));
}

float Adam::Step() {
  double sq = 0.0;
  for (const auto& p : parameters_) {
    COOPNAV_THROW_UNLESS(p.parameter->grad.rows() == p.parameter->value.rows() &&
                             p.parameter->grad.cols() == p.parameter->value.cols(),
                         "nn::Adam: gradient of \"" << p.name << "\" has the wrong shape");
    sq += static_cast<double>(p.parameter->grad.squaredNorm());
  }
  const float norm = static_cast<float>(std::sqrt(sq));
  // One NaN or Inf anywhere makes the sum non-finite (a finite float squared cannot overflow a
  // double), so this single test covers every element; nothing has been written yet.
  if (!std::isfinite(norm)) return norm;
  float grad_scale = 1.0f;
  if (config_.max_grad_norm > 0.0f) {
    // torch.nn.utils.clip_grad_norm_: scale by max_norm / (norm + 1e-6) when that is below 1.
    const float coef = config_.max_grad_norm / (norm + 1e-6f);
    if (coef < 1.0f) grad_scale = coef;
  }
  ++step_;
  const double t = static_cast<double>(step_);
  const float bias_correction1 = static_cast<float>(1.0 - std::pow(static_cast<double>(config_.beta1), t));
  const float bias_correction2 = static_cast<float>(1.0 - std::pow(static_cast<double>(config_.beta2), t));
  // torch.optim.Adam: p -= lr / bc1 * m / (sqrt(v) / sqrt(bc2) + eps).
  const float step_size = config_.learning_rate / bias_correction1;
  const float inv_sqrt_bc2 = 1.0f / std::sqrt(bias_correction2);
  const float b1 = config_.beta1, b2 = config_.beta2, eps = config_.epsilon;
  for (std::size_t k = 0; k < parameters_.size(); ++k) {
    Parameter& p = *parameters_[k].parameter;
    if (grad_scale != 1.0f) p.grad *= grad_scale;
    auto g = p.grad.array();
    auto m = exp_avg_[k].array();
    auto v = exp_avg_sq_[k].array();
    m = b1 * m + (1.0f - b1) * g;
    v = b2 * v + (1.0f - b2) * g.square();
    p.value.array() -= step_size * m / (v.sqrt() * inv_sqrt_bc2 + eps);
    p.MarkChanged();
  }
  return norm;
}

std::string Adam::FirstNonFiniteGradient() const {
  for (const auto& p : parameters_)
    if (!p.parameter->grad.allFinite()) return p.name;
  return "";
}

void Adam::ZeroGrad() {
  for (const auto& p : parameters_) p.parameter->grad.setZero();
}

TensorMap Adam::StateTensors(const std::string& prefix) const {
  TensorMap out;
  for (std::size_t k = 0; k < parameters_.size(); ++k) {
    const Parameter& p = *parameters_[k].parameter;
    for (const auto& [kind, moments] : {std::make_pair("exp_avg.", &exp_avg_), std::make_pair("exp_avg_sq.", &exp_avg_sq_)}) {
      const Matrix& m = (*moments)[k];
      Tensor t;
      t.shape = p.shape;
      t.data.assign(m.data(), m.data() + m.size());
      out[prefix + kind + parameters_[k].name] = std::move(t);
    }
  }
  Tensor step;
  step.shape = {1};
  step.data = {static_cast<float>(step_)};
  out[prefix + "step"] = std::move(step);
  return out;
}

void Adam::LoadStateTensors(const TensorMap& tensors, const std::string& prefix, const std::string& source) {
  auto find = [&](const std::string& name, const std::vector<std::int64_t>& shape) -> const Tensor& {
    const auto it = tensors.find(name);
    COOPNAV_THROW_UNLESS(it != tensors.end(), source << ": optimiser state \"" << name << "\" is missing");
    COOPNAV_THROW_UNLESS(it->second.shape == shape, source << ": optimiser state \"" << name << "\" has the wrong shape");
    return it->second;
  };
  // Check everything before changing anything.
  const float step = find(prefix + "step", {1}).data[0];
  COOPNAV_THROW_UNLESS(step >= 0.0f && step == std::floor(step) && step < 16777216.0f,
                       source << ": optimiser state \"" << prefix << "step\" is not a step count: " << step);
  for (const auto& p : parameters_) {
    find(prefix + "exp_avg." + p.name, p.parameter->shape);
    find(prefix + "exp_avg_sq." + p.name, p.parameter->shape);
  }
  for (std::size_t k = 0; k < parameters_.size(); ++k) {
    const Tensor& m = find(prefix + "exp_avg." + parameters_[k].name, parameters_[k].parameter->shape);
    const Tensor& v = find(prefix + "exp_avg_sq." + parameters_[k].name, parameters_[k].parameter->shape);
    std::copy(m.data.begin(), m.data.end(), exp_avg_[k].data());
    std::copy(v.data.begin(), v.data.end(), exp_avg_sq_[k].data());
  }
  step_ = static_cast<std::int64_t>(step);
}

void PolyakUpdate(const Module& source, float tau, Module* target) {
  COOPNAV_THROW_UNLESS(tau >= 0.0f && tau <= 1.0f, "nn::PolyakUpdate: tau must be in [0, 1], got " << tau);
  const auto src = source.NamedParameters();
  auto dst = target->NamedParameters();
  COOPNAV_THROW_UNLESS(src.size() == dst.size(), "nn::PolyakUpdate: source has " << src.size()
                                                     << " parameters, target " << dst.size());
  for (std::size_t k = 0; k < src.size(); ++k) {
    const Matrix& s = src[k].parameter->value;
    Matrix& d = dst[k].parameter->value;
    COOPNAV_THROW_UNLESS(src[k].name == dst[k].name && s.rows() == d.rows() && s.cols() == d.cols(),
                         "nn::PolyakUpdate: parameter " << k << " is \"" << src[k].name << "\" " << s.rows() << "x"
                                                        << s.cols() << " in the source but \"" << dst[k].name
                                                        << "\" " << d.rows() << "x" << d.cols() << " in the target");
    d = (1.0f - tau) * d + tau * s;
    dst[k].parameter->MarkChanged();
  }
}

}  // namespace coopnav::nn
