// The toy task of the learning sanity tests: a 1-agent point mass, velocity command 0.5 m/step
// per unit action, the goal 5 m along x. Observation: (goal - p) / 10 in entries 0-2 (inside
// MAPPO's 21-dim view too), the rest zero. Reward: progress d_{t-1} - d_t, +1 and terminal on
// arrival (d < 0.5 m); 20 steps per episode (a truncation, not terminal).
#pragma once

#include <cmath>

#include "coopnav/obs/layout.hpp"
#include "coopnav/rl/replay_buffer.hpp"

namespace coopnav::test {

struct PointMass {
  // Plain floats: GCC 12 warns (-Warray-bounds, a false positive) on Eigen's 8-wide packets
  // over a 3-float member.
  float p[3] = {0.0f, 0.0f, 0.0f};
  float goal[3] = {5.0f, 0.0f, 0.0f};
  int t = 0;

  float Distance() const {
    float d2 = 0.0f;
    for (int c = 0; c < 3; ++c) d2 += (goal[c] - p[c]) * (goal[c] - p[c]);
    return std::sqrt(d2);
  }
  RlMatrix Obs() const {
    RlMatrix o = RlMatrix::Zero(1, kObsDim);
    for (int c = 0; c < 3; ++c) o(0, c) = (goal[c] - p[c]) / 10.0f;
    return o;
  }
  // Returns the reward; sets *done (terminal) and *end (episode over).
  float Step(const RlMatrix& a, bool* done, bool* end) {
    const float d0 = Distance();
    for (int c = 0; c < 3; ++c) p[c] += 0.5f * a(0, c);
    ++t;
    const float d1 = Distance();
    *done = d1 < 0.5f;
    *end = *done || t >= 20;
    return d0 - d1 + (*done ? 1.0f : 0.0f);
  }
};

}  // namespace coopnav::test
