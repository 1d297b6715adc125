// Local-optima diagnosis (SPEC S8; paper eq. (local_opt)): the conditions over the last W steps
// of one agent, and the window they are computed from. No trainable parameters; per agent.
// docs/intervention.md, "Diagnosis".
#pragma once

#include <array>
#include <vector>

#include "coopnav/obs/memory.hpp"

namespace coopnav {

struct DiagnosisConfig {
  double hover_span = 0.8;         // m, C_hover: span below this
  double block_distance = 4.0;     // m, C_block: goal closer than this
  double min_progress = 0.02;      // m/step, C_block, C_wander and C_stall: mean progress below this
  double block_reading = 0.25;     // C_block: mean normalised reading towards the goal below this
  double wander_distance = 8.0;    // m, C_wander: goal farther than this
  double wander_span = 4.0;        // m, C_wander: span above this
  bool stall = false;              // C_stall (ours): mean progress below min_progress at any distance and span
  double goal_margin = 0.5;        // m, trigger only when d > r_goal + goal_margin
};

struct LocalOptimaFlags {
  bool hover = false;
  bool repeat = false;
  bool block = false;
  bool wander = false;
  bool stall = false;  // DiagnosisConfig::stall
  bool Any() const { return hover || repeat || block || wander || stall; }
};

// The flags by name, in the order every reader (the binding, the replay page) lists them.
struct LocalOptimaFlagField {
  const char* name;
  bool LocalOptimaFlags::*member;
};
inline constexpr std::array<LocalOptimaFlagField, 5> kLocalOptimaFlagFields = {{
    {"hover", &LocalOptimaFlags::hover},
    {"repeat", &LocalOptimaFlags::repeat},
    {"block", &LocalOptimaFlags::block},
    {"wander", &LocalOptimaFlags::wander},
    {"stall", &LocalOptimaFlags::stall},
}};

// What the diagnosis sees of the last W steps.
struct WindowSummary {
  bool full = false;               // W steps recorded; no condition holds before
  double span = 0.0;               // m
  double unique_ratio = 1.0;       // rho
  double mean_progress = 0.0;      // m/step, (d_oldest - d_now) / (steps in the window - 1)
  double mean_goal_reading = 1.0;  // window mean of the normalised reading of the goal's sector
  double distance = 0.0;           // m, current goal distance
};

// Eq. (local_opt): the conditions of S8 (each false before the window is full).
LocalOptimaFlags DiagnoseLocalOptima(const WindowSummary& window, const DiagnosisConfig& config, double rho_target);
// Triggering is allowed only outside the goal neighbourhood, d > r_goal + goal_margin.
bool TriggerAllowed(double distance, double r_goal, const DiagnosisConfig& config);

// One agent's diagnosis window: the last W goal distances and goal-sector readings, with the
// visit memory's span and unique ratio, summarised and diagnosed after every step.
class DiagnosisMonitor {
 public:
  DiagnosisMonitor(const DiagnosisConfig& config, int window);

  void Reset();
  // After each step, `memory` already holding the new position. Returns the flags of this step.
  const LocalOptimaFlags& Update(double distance, double goal_reading, const VisitMemory& memory);

  const LocalOptimaFlags& flags() const { return flags_; }
  const WindowSummary& summary() const { return summary_; }

 private:
  DiagnosisConfig config_;
  int window_;
  std::vector<double> distances_;  // (<= W) oldest first
  std::vector<double> readings_;   // (<= W) oldest first
  LocalOptimaFlags flags_;
  WindowSummary summary_;
};

}  // namespace coopnav
