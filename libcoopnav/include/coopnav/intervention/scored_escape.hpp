// The scored escape of S8 as a strategy: on a trigger the best candidate of eq. (escape_score)
// (escape_score.hpp); while the override runs, a full re-choice when the way flown has closed,
// else (rescore_each_step) a re-score that switches only to a candidate better by switch_margin.
// Always has a heading, so it is the last strategy of every list. docs/intervention.md,
// "Scored escape".
#pragma once

#include <vector>

#include "coopnav/env/config.hpp"
#include "coopnav/intervention/escape.hpp"
#include "coopnav/intervention/escape_score.hpp"

namespace coopnav {

struct ScoredEscapeConfig {
  EscapeScoreConfig score;
  double replan_clearance = 1.0;  // m, re-choose when the corridor of the way flown is shorter
  bool rescore_each_step = true;  // re-score at every overridden step...
  double switch_margin = 0.15;    // ...switching only for a score this much better (hysteresis)
  // Decay of the recent mean motion the backtracking penalty reads (an exponential average of
  // the per-step displacement, so it still points the way the agent came after a hover).
  double motion_decay = 0.95;
};

class ScoredEscape final : public EscapeStrategy {
 public:
  ScoredEscape(const ScoredEscapeConfig& config, const BodyCorridor& corridor, const LidarConfig& lidar);

  void Resize(int num_agents, const Eigen::Vector2d& bounds_min, const Eigen::Vector2d& bounds_max) override;
  void Reset(const WorldState& state) override;
  bool Start(const EscapeContext& context, EscapeHeading* heading) override;
  bool Follow(const EscapeContext& context, EscapeHeading* heading) override;

  // The candidates last scored for agent i (kept while its override runs; empty after Reset).
  const EscapeChoice& choice(int i) const { return choices_[i]; }

 private:
  void Choose(const EscapeContext& context, EscapeHeading* heading);

  ScoredEscapeConfig config_;
  BodyCorridor corridor_;
  LidarConfig lidar_;
  std::vector<EscapeChoice> choices_;  // (N)
};

}  // namespace coopnav
