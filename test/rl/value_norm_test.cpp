// ValueNorm (rl/value_norm.hpp) against an independent long-double reference on scripted
// batches: the closed form of the debiased moving averages, the variance floor, the
// normalise / de-normalise round trip, and the checkpoint tensor.
#include "coopnav/rl/value_norm.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/core/rng.hpp"

using Catch::Matchers::Contains;

namespace {

// The closed form after k updates with batch means a_j and mean squares q_j (j = 1..k):
//   m = sum_j (1 - b) b^(k - j) a_j,  d = 1 - b^k,  mean = m / max(d, eps),
//   var = max(m2 / max(d, eps) - mean^2, 0.01).
struct Reference {
  std::vector<long double> a, q;
  void Add(const std::vector<float>& x) {
    long double s = 0, s2 = 0;
    for (float v : x) {
      s += v;
      s2 += static_cast<long double>(v) * v;
    }
    a.push_back(s / x.size());
    q.push_back(s2 / x.size());
  }
  std::pair<long double, long double> MeanVar(long double b) const {
    const std::size_t k = a.size();
    long double m = 0, m2 = 0;
    for (std::size_t j = 0; j < k; ++j) {
      const long double w = (1 - b) * std::pow(b, static_cast<long double>(k - 1 - j));
      m += w * a[j];
      m2 += w * q[j];
    }
    const long double d = std::max(1 - std::pow(b, static_cast<long double>(k)), 1e-5L);
    const long double mean = m / d;
    return {mean, std::max(m2 / d - mean * mean, 1e-2L)};
  }
};

}  // namespace

TEST_CASE("ValueNorm matches the debiased moving averages of a double-precision reference", "[rl][mappo][value_norm]") {
  const double beta = GENERATE(0.99999, 0.9);  // the reference's beta, and a fast-forgetting one
  REQUIRE(coopnav::ValueNorm::kBeta == 0.99999);
  coopnav::ValueNorm norm(beta);
  // Before any update: mean 0, the variance floor (the reference's clamps).
  CHECK(norm.mean() == 0.0);
  CHECK(norm.variance() == Approx(1e-2));
  CHECK(norm.Normalize(0.5f) == Approx(5.0f));
  Reference ref;
  coopnav::Rng rng(5);
  for (int k = 0; k < 40; ++k) {
    // Batches of varying size, with a drifting mean and a scale of ~10 (returns of S7 rewards).
    std::vector<float> x(static_cast<std::size_t>(3 + k % 7));
    for (float& v : x) v = static_cast<float>(20.0 + 0.5 * k + 10.0 * rng.Normal());
    norm.Update(x.data(), static_cast<int>(x.size()));
    ref.Add(x);
    const auto [mean, var] = ref.MeanVar(beta);
    INFO("update " << k);
    CHECK(norm.mean() == Approx(static_cast<double>(mean)).epsilon(1e-9));
    CHECK(norm.variance() == Approx(static_cast<double>(var)).epsilon(1e-7));
  }
  // With beta = 0.99999 and 40 updates the debiased mean is, to 1e-4, the plain mean of the batch means.
  if (beta == coopnav::ValueNorm::kBeta) {
    long double plain = 0;
    for (long double a : ref.a) plain += a;
    plain /= ref.a.size();
    CHECK(norm.mean() == Approx(static_cast<double>(plain)).epsilon(1e-4));
  }
  // Normalise / de-normalise round trip, and the normalised values against the reference.
  const auto [mean, var] = ref.MeanVar(beta);
  for (float x : {-50.0f, -1.0f, 0.0f, 3.25f, 41.0f, 1000.0f}) {
    const float y = norm.Normalize(x);
    CHECK(y == Approx(static_cast<double>((x - mean) / std::sqrt(var))).epsilon(1e-6));
    CHECK(norm.Denormalize(y) == Approx(x).epsilon(1e-6).margin(1e-5));
  }
}

TEST_CASE("ValueNorm floors the variance of constant returns", "[rl][mappo][value_norm]") {
  coopnav::ValueNorm norm;
  const std::vector<float> x(8, 3.0f);
  for (int k = 0; k < 5; ++k) norm.Update(x.data(), 8);
  CHECK(norm.mean() == Approx(3.0).epsilon(1e-12));
  CHECK(norm.variance() == Approx(1e-2));
  CHECK(norm.Normalize(3.1f) == Approx(1.0f).epsilon(1e-5));
  CHECK_THROWS_WITH(norm.Update(x.data(), 0), Contains("non-empty"));
  CHECK_THROWS_WITH(coopnav::ValueNorm(1.0), Contains("beta"));
}

TEST_CASE("ValueNorm statistics round-trip bit for bit through their checkpoint tensor", "[rl][mappo][value_norm]") {
  coopnav::ValueNorm a;
  const std::vector<float> x{1.5f, -2.25f, 7.0f, 0.125f};
  for (int k = 0; k < 3; ++k) a.Update(x.data(), 4);
  coopnav::nn::TensorMap t;
  a.SaveTensors("value_norm", &t);
  coopnav::ValueNorm b;
  b.LoadTensors(t, "value_norm", "ckpt.safetensors");
  CHECK(b.running_mean() == a.running_mean());
  CHECK(b.running_mean_sq() == a.running_mean_sq());
  CHECK(b.debiasing_term() == a.debiasing_term());
  CHECK(b.Normalize(2.0f) == a.Normalize(2.0f));
  // Missing or malformed statistics are refused, naming the file and the tensor.
  CHECK_THROWS_WITH(b.LoadTensors({}, "value_norm", "ckpt.safetensors"),
                    Contains("ckpt.safetensors") && Contains("missing tensor value_norm"));
  coopnav::nn::TensorMap bad = t;
  bad["value_norm"].data.pop_back();
  CHECK_THROWS_WITH(b.LoadTensors(bad, "value_norm", "ckpt.safetensors"),
                    Contains("ckpt.safetensors") && Contains("value_norm"));
  // A debiasing term outside [0, 1] is not a statistic ValueNorm can have written.
  coopnav::ValueNorm c;
  c.LoadTensors(t, "value_norm", "x");
  coopnav::nn::TensorMap wrong = t;
  for (int k = 8; k < 12; ++k) wrong["value_norm"].data[static_cast<std::size_t>(k)] = 65535.0f;  // NaN bits
  CHECK_THROWS_WITH(c.LoadTensors(wrong, "value_norm", "ckpt.safetensors"),
                    Contains("ckpt.safetensors") && Contains("not value-normalisation statistics"));
}
