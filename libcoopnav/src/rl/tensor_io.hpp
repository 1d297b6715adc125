// Checkpoint helpers shared by the learner and the buffers: everything goes into float32
// safetensors tensors. Integers below 2^24 are exact in float32; 64-bit words (RNG states,
// double bit patterns) are split into four exact 16-bit pieces.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/nn/safetensors.hpp"
#include "coopnav/nn/tape.hpp"

namespace coopnav::detail {

// FNV-1a 64 over `n` bytes, continuing from `h` (checksums of checkpoint files, learner hashes).
inline constexpr std::uint64_t kFnv1aBasis = 1469598103934665603ULL;
inline std::uint64_t Fnv1a(const void* data, std::size_t n, std::uint64_t h = kFnv1aBasis) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t k = 0; k < n; ++k) {
    h ^= p[k];
    h *= 1099511628211ULL;
  }
  return h;
}

// FNV-1a over every tensor of a learner's state, in name order: each name's bytes, then its
// floats' bytes (MasacLearner's and MappoLearner's hashes for determinism checks).
inline std::uint64_t HashTensors(const nn::TensorMap& tensors) {
  std::uint64_t h = kFnv1aBasis;
  for (const auto& [name, tensor] : tensors) {
    h = Fnv1a(name.data(), name.size(), h);
    h = Fnv1a(tensor.data.data(), tensor.data.size() * sizeof(float), h);
  }
  return h;
}

inline nn::Tensor PackU64(const std::vector<std::uint64_t>& words) {
  nn::Tensor t;
  t.shape = {static_cast<std::int64_t>(4 * words.size())};
  for (std::uint64_t w : words)
    for (int k = 0; k < 4; ++k) t.data.push_back(static_cast<float>((w >> (16 * k)) & 0xffffu));
  return t;
}

inline std::vector<std::uint64_t> UnpackU64(const nn::Tensor& t, std::size_t count, const std::string& where) {
  COOPNAV_THROW_UNLESS(t.shape == std::vector<std::int64_t>{static_cast<std::int64_t>(4 * count)} && t.data.size() == 4 * count,
                       where << ": expected shape [" << 4 * count << "]");
  std::vector<std::uint64_t> out(count, 0);
  for (std::size_t w = 0; w < count; ++w)
    for (int k = 0; k < 4; ++k) {
      const float v = t.data[4 * w + k];
      COOPNAV_THROW_UNLESS(v >= 0.0f && v <= 65535.0f && v == std::floor(v), where << ": bad packed value " << v);
      out[w] |= static_cast<std::uint64_t>(v) << (16 * k);
    }
  return out;
}

inline std::uint64_t DoubleBits(double x) {
  std::uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

inline double BitsDouble(std::uint64_t u) {
  double x;
  std::memcpy(&x, &u, sizeof x);
  return x;
}

inline nn::Tensor MatrixTensor(const nn::Matrix& m) {
  nn::Tensor t;
  t.shape = {static_cast<std::int64_t>(m.rows()), static_cast<std::int64_t>(m.cols())};
  t.data.assign(m.data(), m.data() + m.size());
  return t;
}

inline nn::Tensor VectorTensor(const std::vector<float>& v) {
  nn::Tensor t;
  t.shape = {static_cast<std::int64_t>(v.size())};
  t.data = v;
  return t;
}

inline const nn::Tensor& NeedTensor(const nn::TensorMap& m, const std::string& name, const std::string& source) {
  const auto it = m.find(name);
  COOPNAV_THROW_UNLESS(it != m.end(), source << ": missing tensor " << name);
  return it->second;
}

// Copies a 2-D tensor into `out`, checking the column count (rows are free when `rows` < 0).
inline void TensorMatrix(const nn::Tensor& t, std::int64_t rows, std::int64_t cols, const std::string& where, nn::Matrix* out) {
  COOPNAV_THROW_UNLESS(t.shape.size() == 2 && t.shape[1] == cols && (rows < 0 || t.shape[0] == rows),
                       where << ": expected shape [" << (rows < 0 ? std::string("*") : std::to_string(rows)) << ", " << cols << "]");
  out->resize(t.shape[0], t.shape[1]);
  std::copy(t.data.begin(), t.data.end(), out->data());
}

// The buffers' Load: tensor `name` of `in` as the first `rows` rows of `dst` (its column count
// checked), through the scratch matrix `scratch`.
inline void LoadRows(const nn::TensorMap& in, const std::string& name, int rows, const std::string& source,
                     nn::Matrix* scratch, nn::Matrix* dst) {
  TensorMatrix(NeedTensor(in, name, source), rows, dst->cols(), source + ": " + name, scratch);
  dst->topRows(rows) = *scratch;
}

// The buffers' Load: tensor `name` of `in`, which must hold exactly `size` values.
inline const std::vector<float>& NeedValues(const nn::TensorMap& in, const std::string& name, int size,
                                            const std::string& source) {
  const nn::Tensor& t = NeedTensor(in, name, source);
  COOPNAV_THROW_UNLESS(static_cast<int>(t.data.size()) == size, source << ": " << name << ": expected " << size << " values");
  return t.data;
}

}  // namespace coopnav::detail
