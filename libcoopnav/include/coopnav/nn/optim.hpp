// Adam (bias-corrected, as torch.optim.Adam with default options) with optional global-norm
// gradient clipping (as torch.nn.utils.clip_grad_norm_), and Polyak averaging of parameter sets.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "coopnav/nn/modules.hpp"
#include "coopnav/nn/safetensors.hpp"

namespace coopnav::nn {

struct AdamConfig {
  float learning_rate = 1e-3f;
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float epsilon = 1e-8f;
  float max_grad_norm = 0.0f;  // clip the global L2 norm of all gradients to this; <= 0: no clipping

  void Validate() const;
};

class Adam {
 public:
  // The parameters (usually module.NamedParameters()) must outlive the optimiser. Their order
  // is the order of the moments in StateTensors().
  Adam(std::vector<NamedParameter> parameters, const AdamConfig& config);

  // One update from the accumulated Parameter::grad; returns the global gradient norm before
  // clipping. Gradients are left in place (clipped, if clipping is on); call ZeroGrad() next.
  // A non-finite gradient (any NaN or Inf, so a non-finite norm) is refused: the parameters,
  // the moments and the step count stay bitwise unchanged, and the non-finite norm is returned.
  float Step();
  // Name of the first parameter whose gradient holds a NaN or Inf ("" if none), for messages.
  std::string FirstNonFiniteGradient() const;
  void ZeroGrad();

  std::int64_t step_count() const { return step_; }
  const AdamConfig& config() const { return config_; }
  void set_learning_rate(float learning_rate) { config_.learning_rate = learning_rate; }
  const std::vector<NamedParameter>& parameters() const { return parameters_; }

  // Optimiser state for checkpoints: "<prefix>exp_avg.<name>", "<prefix>exp_avg_sq.<name>"
  // (PyTorch's names for the moments) and "<prefix>step" ([1], exact up to 2^24 steps).
  TensorMap StateTensors(const std::string& prefix) const;
  // Restores the state saved by StateTensors; `source` names the file in error messages.
  void LoadStateTensors(const TensorMap& tensors, const std::string& prefix, const std::string& source);

 private:
  std::vector<NamedParameter> parameters_;
  std::vector<Matrix> exp_avg_;
  std::vector<Matrix> exp_avg_sq_;
  AdamConfig config_;
  std::int64_t step_ = 0;
};

// Test hook of the learners' updates: called just before an optimiser step with the step's name
// (e.g. "critic", "agent1.actor") and its parameters, whose gradients it may edit (to inject a
// NaN). Empty in normal use.
using GradientHook = std::function<void(const std::string& step, const std::vector<NamedParameter>& parameters)>;

// The global L2 norm of the gradients (computed in double).
float GradientNorm(const std::vector<Parameter*>& parameters);

// target <- (1 - tau) target + tau source, parameter by parameter (names and shapes must match).
void PolyakUpdate(const Module& source, float tau, Module* target);

}  // namespace coopnav::nn
