// The toy task of the learning sanity tests: a 1-agent point mass, velocity command 0.5 m/step
// per unit action, the goal 5 m along x. Observation: (goal - p) / 10 in entries 0-2 (inside
// MAPPO's 21-dim view too), the rest zero. Reward: progress d_{t-1} - d_t, +1 and terminal on
// arrival (d < 0.5 m); 20 steps per episode (a truncation, not terminal).
#pragma once

#include <Eigen/Core>

#include "coopnav/obs/layout.hpp"
#include "coopnav/rl/replay_buffer.hpp"

namespace coopnav::test {

struct PointMass {
  Eigen::Vector3f p = Eigen::Vector3f::Zero();
  Eigen::Vector3f goal{5.0f, 0.0f, 0.0f};
  int t = 0;

  RlMatrix Obs() const {
    RlMatrix o = RlMatrix::Zero(1, kObsDim);
    o.block(0, 0, 1, 3) = ((goal - p) / 10.0f).transpose();
    return o;
  }
  // Returns the reward; sets *done (terminal) and *end (episode over).
  float Step(const RlMatrix& a, bool* done, bool* end) {
    const float d0 = (goal - p).norm();
    p += 0.5f * a.row(0).transpose();
    ++t;
    const float d1 = (goal - p).norm();
    *done = d1 < 0.5f;
    *end = *done || t >= 20;
    return d0 - d1 + (*done ? 1.0f : 0.0f);
  }
};

}  // namespace coopnav::test
