#include "coopnav/core/rng.hpp"

#include <cmath>

#include "coopnav/core/error.hpp"

namespace coopnav {
namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;
inline std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
}  // namespace

std::uint64_t SplitMix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

Rng::Rng(std::uint64_t seed) {
  std::uint64_t x = seed;
  for (auto& word : s_) word = SplitMix64(x);
}

Rng Rng::Fork(std::uint64_t stream) {
  std::uint64_t x = NextU64() ^ (stream * 0xd1b54a32d192ed03ULL);
  Rng child(SplitMix64(x));
  return child;
}

std::uint64_t Rng::NextU64() {
  const std::uint64_t result = Rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = Rotl(s_[3], 45);
  return result;
}

double Rng::Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }

std::uint64_t Rng::UniformInt(std::uint64_t n) {
  COOPNAV_THROW_UNLESS(n > 0, "Rng::UniformInt: n must be positive");
  // Lemire-style rejection: unbiased for every n.
  const std::uint64_t limit = -n % n;  // (2^64 - n) mod n
  for (;;) {
    const std::uint64_t x = NextU64();
    const unsigned __int128 m = static_cast<unsigned __int128>(x) * n;
    if (static_cast<std::uint64_t>(m) >= limit) return static_cast<std::uint64_t>(m >> 64);
  }
}

double Rng::Normal() {
  double u1 = Uniform();
  const double u2 = Uniform();
  if (u1 < 1e-300) u1 = 1e-300;  // log(0) guard; probability 2^-53 per draw
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
}

}  // namespace coopnav
