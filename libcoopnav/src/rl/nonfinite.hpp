// Non-finite guards of the MASAC and MAPPO updates (docs/reliability.md, section 5): find the
// first NaN or Inf in an input and describe it, and take an optimiser step only when its loss and
// gradients are finite. A refused step leaves the parameters and Adam moments bitwise unchanged.
#pragma once

#include <string>

#include "coopnav/nn/optim.hpp"
#include "coopnav/nn/tape.hpp"
#include "coopnav/obs/layout.hpp"

namespace coopnav::detail {

// How the rows and columns of a checked matrix are described in the message.
enum class Layout {
  kPlain,         // "row r, column c"
  kWindows,       // rows b*K + k of one agent's windows, columns observation indices
  kJointObs,      // rows samples, columns agent-major observations (N * d_obs)
  kJointActions,  // rows samples, columns agent-major actions (N * A)
  kObs,           // rows agents, columns observation indices (N x d_obs)
};

// m.allFinite(), as one vectorised sum: x * 0 is +-0 for every finite x and NaN for an Inf or a
// NaN, and a sum with a NaN in it is NaN. (Eigen 3.4's allFinite ends in a scalar loop over a
// comparison, which cost about 3% of a trial-J update.)
inline bool AllFinite(const nn::Matrix& m) { return (m.array() * 0.0f).sum() == 0.0f; }

// "" when every entry of `m` is finite; otherwise e.g. "batch.state: sample 3, agent 1
// observation index 4 (velocity) = nan". `window` is K for kWindows.
// `obs`: the observation layout that names the columns of kWindows, kJointObs and kObs.
std::string DescribeNonFinite(const nn::Matrix& m, const std::string& name, Layout layout = Layout::kPlain, int window = 1,
                              const ObsLayout& obs = ObsLayout::Paper());

// Calls `hook` (if set), then Adam's step unless `loss` or a gradient is non-finite. Returns ""
// when the step was applied, otherwise what was non-finite, e.g. "critic loss = inf" or
// "agent1.actor gradient of lstm.weight_hh_l0". `name` names the step.
std::string GuardedStep(nn::Adam* adam, float loss, const std::string& name, const nn::GradientHook& hook);

}  // namespace coopnav::detail
