#include "coopnav/intervention/escape_score.hpp"

#include <algorithm>
#include <cmath>

#include "coopnav/core/error.hpp"

namespace coopnav {
namespace {

constexpr double kTwoPi = 6.283185307179586476925;
constexpr double kMinMotion = 1e-3;  // m; a smaller window displacement has no direction

// Visits under the probe disk: the most-visited cell among the centre and 8 rim points that lie
// inside the grid.
int ProbeCount(const VisitMemory& memory, const Eigen::Vector2d& p, double radius) {
  int count = memory.Count(p);
  if (radius <= 0.0) return count;
  for (int j = 0; j < 8; ++j) {
    const double a = kTwoPi * j / 8;
    const Eigen::Vector2d q = p + radius * Eigen::Vector2d(std::cos(a), std::sin(a));
    if (memory.Contains(q)) count = std::max(count, memory.Count(q));
  }
  return count;
}

}  // namespace

void EscapeChoice::Clear() {
  candidates.clear();
  openings.clear();
  best = 0;
  dead_end = false;
  num_blocked = 0;
}

void ChooseEscapeDirection(const Eigen::Vector2d& position, const VisitMemory& memory, const float* ranges,
                           int num_rays, double lidar_range, const Eigen::Vector2d& recent_motion,
                           const EscapeScoreConfig& c, const BodyCorridor& corridor, EscapeChoice* choice,
                           const Eigen::Vector2d& goal_direction) {
  COOPNAV_THROW_UNLESS(c.num_candidates >= 1, "intervention: num_candidates must be >= 1");
  choice->candidates.resize(c.num_candidates);
  const double motion_norm = recent_motion.norm();
  const double goal_norm = goal_direction.norm();
  const NoveltyProbes& probes = c.probes;
  // Clearance, novelty and penalty of the candidate flying `e.angle`.
  const auto assess = [&](EscapeCandidate& e, double half_width) {
    const Eigen::Vector2d dir(std::cos(e.angle), std::sin(e.angle));
    e.clearance = DirectionalClearance(ranges, num_rays, e.angle, half_width, corridor.contact_half_width);
    // Novelty of the cells ahead. A cell behind the first obstacle cannot be reached along this
    // direction, so it counts as nothing new rather than as an unexplored promise.
    double novelty = 0.0;
    int count_probes = 0, revisits = 0;
    for (double s = probes.near; s <= probes.far + 1e-9; s += probes.step) {
      ++count_probes;
      const Eigen::Vector2d p = position + s * dir;
      if (s > e.clearance || !memory.Contains(p)) {
        ++revisits;  // unreachable counts against the direction like a revisit
        continue;
      }
      const int count = ProbeCount(memory, p, probes.radius);
      novelty += CountNovelty(count);
      revisits += count > 0 ? 1 : 0;
    }
    e.novelty = count_probes > 0 ? novelty / count_probes : 0.0;
    const double backtrack = motion_norm > kMinMotion ? std::max(0.0, -dir.dot(recent_motion) / motion_norm) : 0.0;
    const double regress = goal_norm > kMinMotion ? std::max(0.0, -dir.dot(goal_direction) / goal_norm) : 0.0;
    e.penalty = backtrack + (count_probes > 0 ? static_cast<double>(revisits) / count_probes : 0.0) +
                c.goal_regress * regress;
  };
  int blocked = 0;
  for (int k = 0; k < c.num_candidates; ++k) {
    EscapeCandidate& e = choice->candidates[k];
    e.angle = kTwoPi * k / c.num_candidates;
    assess(e, corridor.half_width);
    blocked += e.clearance < c.dead_end.clearance ? 1 : 0;
  }
  // The dead-end test counts the uniform candidates only, with or without openings.
  choice->num_blocked = blocked;
  choice->dead_end = blocked >= c.dead_end.count;
  if (c.openings) {
    const double opening_half_width = c.openings->half_width > 0.0 ? c.openings->half_width : corridor.half_width;
    OpeningDirections(ranges, num_rays, std::min(c.openings->depth, lidar_range), 2.0 * opening_half_width,
                      &choice->openings);
    for (const double angle : choice->openings) {
      // Only openings on the goal's side: the uniform directions already cover the way back.
      if (goal_norm > kMinMotion && goal_direction.dot(Eigen::Vector2d(std::cos(angle), std::sin(angle))) < 0.0) continue;
      choice->candidates.emplace_back();
      choice->candidates.back().angle = angle;
      assess(choice->candidates.back(), opening_half_width);
    }
  }
  const EscapeWeights& w = choice->dead_end ? c.dead_end.weights : c.weights;
  const double horizon = std::min(c.clearance_horizon, lidar_range);
  choice->best = 0;
  for (int k = 0; k < static_cast<int>(choice->candidates.size()); ++k) {
    EscapeCandidate& e = choice->candidates[k];
    // Eq. (escape_score): f = w_nu nu + w_cl cl - w_r pen, clearance normalised to [0, 1].
    e.score = w.novelty * e.novelty + w.clearance * std::min(1.0, e.clearance / horizon) - w.penalty * e.penalty;
    if (e.score > choice->candidates[choice->best].score) choice->best = k;
  }
}

}  // namespace coopnav
