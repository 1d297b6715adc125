// Running mean and variance of the value targets, as the ValueNorm of the MAPPO reference
// implementation (marlbenchmark/on-policy, onpolicy/utils/valuenorm.py; docs/mappo.md, "Value
// normalisation"): debiased exponential moving averages of the batch mean and the batch mean of
// squares,
//   m   <- beta m   + (1 - beta) mean(x)       d <- beta d + (1 - beta)
//   m2  <- beta m2  + (1 - beta) mean(x^2)
//   mean = m / max(d, eps),  var = max(m2 / max(d, eps) - mean^2, min_var),
// one update per call whatever the batch size (the reference's per_element_update = false).
// With beta = 0.99999 the debiased mean is, over the first ~10^4 updates, very nearly the plain
// average of the batch means. The statistics are kept in double (the reference: float32) so that
// they do not drift over 10^5 updates; Normalize / Denormalize round to float at the end.
#pragma once

#include <string>

#include "coopnav/nn/safetensors.hpp"

namespace coopnav {

class ValueNorm {
 public:
  static constexpr double kBeta = 0.99999;    // the reference's default
  static constexpr double kEpsilon = 1e-5;    // floor of the debiasing term
  static constexpr double kMinVariance = 1e-2;  // floor of the variance

  explicit ValueNorm(double beta = kBeta);

  // One update with the batch x[0..n) (n >= 1).
  void Update(const float* x, int n);
  // Debiased mean and variance (before any update: mean 0, variance kMinVariance).
  double mean() const;
  double variance() const;
  // (x - mean) / sqrt(var) and back.
  float Normalize(float x) const;
  float Denormalize(float y) const;

  double beta() const { return beta_; }
  double running_mean() const { return running_mean_; }
  double running_mean_sq() const { return running_mean_sq_; }
  double debiasing_term() const { return debiasing_term_; }

  // The three running sums (exact double bit patterns) as tensor `name`; Load throws naming
  // `source` and the tensor if it is missing or malformed.
  void SaveTensors(const std::string& name, nn::TensorMap* out) const;
  void LoadTensors(const nn::TensorMap& in, const std::string& name, const std::string& source);

 private:
  double beta_;
  double running_mean_ = 0.0;
  double running_mean_sq_ = 0.0;
  double debiasing_term_ = 0.0;
};

}  // namespace coopnav
