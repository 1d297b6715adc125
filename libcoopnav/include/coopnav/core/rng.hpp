// The project's only random number generator: xoshiro256** seeded through SplitMix64.
// Always passed explicitly (`Rng&`); never a global. Distributions are implemented here, not
// taken from <random>, whose distributions differ between standard libraries: the same seed
// gives the same numbers everywhere.
#pragma once

#include <array>
#include <cstdint>

namespace coopnav {

class Rng {
 public:
  using State = std::array<std::uint64_t, 4>;

  explicit Rng(std::uint64_t seed = 0);

  // A child generator for one use (an agent, an episode, a network's initialisation). The child
  // depends on this generator's state and on `stream`; the parent advances by one draw.
  Rng Fork(std::uint64_t stream);

  std::uint64_t NextU64();
  // Uniform in [0, 1), 53 random bits.
  double Uniform();
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n), n > 0, without modulo bias.
  std::uint64_t UniformInt(std::uint64_t n);
  // Standard normal (Box-Muller; no cached second value, so the state is the whole story).
  double Normal();

  const State& state() const { return s_; }
  void set_state(const State& s) { s_ = s; }

 private:
  State s_;
};

// SplitMix64 step, also a good 64-bit mixer for deriving seeds.
std::uint64_t SplitMix64(std::uint64_t& x);

}  // namespace coopnav
