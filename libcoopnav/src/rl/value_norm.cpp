#include "coopnav/rl/value_norm.hpp"

#include <algorithm>
#include <cmath>

#include "coopnav/core/error.hpp"
#include "rl/tensor_io.hpp"

namespace coopnav {

ValueNorm::ValueNorm(double beta) : beta_(beta) {
  COOPNAV_THROW_UNLESS(beta > 0.0 && beta < 1.0, "ValueNorm: beta: expected in (0, 1), got " << beta);
}

void ValueNorm::Update(const float* x, int n) {
  COOPNAV_THROW_UNLESS(n >= 1, "ValueNorm::Update: expected a non-empty batch, got " << n << " values");
  double sum = 0.0, sq = 0.0;
  for (int k = 0; k < n; ++k) {
    sum += x[k];
    sq += static_cast<double>(x[k]) * x[k];
  }
  running_mean_ = beta_ * running_mean_ + (1.0 - beta_) * (sum / n);
  running_mean_sq_ = beta_ * running_mean_sq_ + (1.0 - beta_) * (sq / n);
  debiasing_term_ = beta_ * debiasing_term_ + (1.0 - beta_);
}

double ValueNorm::mean() const { return running_mean_ / std::max(debiasing_term_, kEpsilon); }

double ValueNorm::variance() const {
  const double m = mean();
  return std::max(running_mean_sq_ / std::max(debiasing_term_, kEpsilon) - m * m, kMinVariance);
}

float ValueNorm::Normalize(float x) const { return static_cast<float>((x - mean()) / std::sqrt(variance())); }

float ValueNorm::Denormalize(float y) const { return static_cast<float>(y * std::sqrt(variance()) + mean()); }

void ValueNorm::SaveTensors(const std::string& name, nn::TensorMap* out) const {
  (*out)[name] = detail::PackU64({detail::DoubleBits(running_mean_), detail::DoubleBits(running_mean_sq_),
                                  detail::DoubleBits(debiasing_term_)});
}

void ValueNorm::LoadTensors(const nn::TensorMap& in, const std::string& name, const std::string& source) {
  const std::vector<std::uint64_t> w = detail::UnpackU64(detail::NeedTensor(in, name, source), 3, source + ": " + name);
  const double m = detail::BitsDouble(w[0]), m2 = detail::BitsDouble(w[1]), d = detail::BitsDouble(w[2]);
  COOPNAV_THROW_UNLESS(std::isfinite(m) && std::isfinite(m2) && std::isfinite(d) && d >= 0.0 && d <= 1.0 && m2 >= 0.0,
                       source << ": " << name << ": not value-normalisation statistics (running mean " << m
                              << ", mean of squares " << m2 << ", debiasing term " << d << ")");
  running_mean_ = m;
  running_mean_sq_ = m2;
  debiasing_term_ = d;
}

}  // namespace coopnav
