// The escape direction of S8, paper eq. (escape_score): num_candidates horizontal directions,
// each scored f = w_nu nu + w_cl cl - w_r pen from the visit memory and the current scan, with
// the clearance-dominant weights of the dead-end mode, and optionally one more candidate per
// opening of the scan on the goal's side. A pure function; ScoredEscape (scored_escape.hpp)
// flies it. docs/intervention.md, "Scored escape".
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "coopnav/obs/memory.hpp"
#include "coopnav/obs/scan_geometry.hpp"

namespace coopnav {

// Novelty probes along a direction: cells near, near + step, ..., far metres out. A probe reads
// the most-visited cell under a disk of `radius` (centre and 8 rim points; 0 = the centre cell).
struct NoveltyProbes {
  double near = 1.0;    // m
  double far = 4.0;     // m
  double step = 1.0;    // m
  double radius = 0.45; // m
};

struct EscapeWeights {
  double novelty = 1.0;    // w_nu
  double clearance = 1.0;  // w_cl (clearance normalised by the clearance horizon)
  double penalty = 0.5;    // w_r
};

// Dead end: at least `count` uniform candidates with less than `clearance` switch the weights.
struct DeadEndMode {
  double clearance = 1.5;  // m
  int count = 11;
  EscapeWeights weights{0.2, 2.0, 0.0};
};

// Opening candidates (ours): one direction per opening of the scan (OpeningDirections) reaching
// `depth`, wide enough for the opening corridor, on the goal's side.
struct OpeningsConfig {
  double depth = 6.0;       // m, capped at the LiDAR range
  double half_width = 0.0;  // m, the openings' body corridor; 0 = the corridor's half_width
};

struct EscapeScoreConfig {
  int num_candidates = 16;          // uniform directions phi_k = 2 pi k / num_candidates
  NoveltyProbes probes;
  EscapeWeights weights;
  DeadEndMode dead_end;
  double clearance_horizon = 4.0;   // m, clearance beyond this counts as fully clear
  double goal_regress = 1.0;        // weight of moving away from the goal inside pen
  std::optional<OpeningsConfig> openings;  // absent = the uniform candidates only
};

struct EscapeCandidate {
  double angle = 0.0;      // rad from +x, CCW
  double novelty = 0.0;    // nu: mean 1/sqrt(c + 1) over the probed cells (0 outside the grid)
  double clearance = 0.0;  // m, free length of the body corridor along the angle (LiDAR)
  double penalty = 0.0;    // pen: backtracking + revisit fraction + goal_regress * regress, each in [0, 1]
  double score = 0.0;      // f, eq. (escape_score)
};

struct EscapeChoice {
  int best = 0;            // index into candidates
  bool dead_end = false;
  int num_blocked = 0;     // uniform candidates with clearance < dead_end.clearance
  // (num_candidates) uniform directions, then one per opening on the goal's side.
  std::vector<EscapeCandidate> candidates;
  std::vector<double> openings;  // every opening of the scan, goal side or not
  double angle() const { return candidates.empty() ? 0.0 : candidates[best].angle; }
  // Empty, keeping the buffers' capacity.
  void Clear();
};

// Scores the candidates and picks the best. `recent_motion` is the mean horizontal motion
// (backtracking = moving against it); `goal_direction` (any length; zero = unknown) feeds the
// goal_regress term and the openings' goal side.
void ChooseEscapeDirection(const Eigen::Vector2d& position, const VisitMemory& memory, const float* ranges,
                           int num_rays, double lidar_range, const Eigen::Vector2d& recent_motion,
                           const EscapeScoreConfig& config, const BodyCorridor& corridor, EscapeChoice* choice,
                           const Eigen::Vector2d& goal_direction = Eigen::Vector2d::Zero());

}  // namespace coopnav
