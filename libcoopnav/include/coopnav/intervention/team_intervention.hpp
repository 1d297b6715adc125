// The intervention of one team (S8): each agent's diagnosis, override schedule and escape
// heading, the escape strategies built once from the config, and the per-agent trace every
// reader (NavEnv's step info, the replay page, the binding) takes. NavEnv's step calls it at two
// points. docs/intervention.md.
//
//   TeamIntervention team(task.intervention, task.obs.memory.window, sim);
//   team.Resize(n, bounds_min, bounds_max);  // a new scenario
//   team.Reset(state);                        // each episode's start
//   // each step: for each agent, Override(i, state, memory[i], &action) replaces its command when
//   // true; the simulator steps; team.Observe(state); then for each agent, with `moved` its
//   // horizontal displacement, memory[i].Visit(position) and Diagnose(i, state, memory[i], moved).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "coopnav/env/config.hpp"
#include "coopnav/intervention/config.hpp"

namespace coopnav {

struct WorldState;  // env/world.hpp

// Agent i's intervention after the last step.
struct InterventionTrace {
  LocalOptimaFlags flags;     // the diagnosis of the last step
  WindowSummary window;       // what it saw
  bool active = false;        // the next action is overridden
  bool approaching = false;   // ...flying the goal's bearing
  int timer = 0;              // steps left of the running override
  int cooldown = 0;           // steps left before the next trigger
  int level = 0;              // graded level of the current or last override
  int overridden_steps = 0;   // steps into the current override
  EscapeHeading heading;      // the escape's heading (dead_end: chosen in dead-end mode this step)
};

class TeamIntervention {
 public:
  // `window` is the diagnosis window W (MemoryConfig::window); `sim` gives the LiDAR, the UAV's
  // radius, its take-off altitude (the override's) and r_goal.
  TeamIntervention(const InterventionConfig& config, int window, const SimConfig& sim);
  ~TeamIntervention();
  TeamIntervention(TeamIntervention&&) noexcept;
  TeamIntervention& operator=(TeamIntervention&&) noexcept;

  // Sizes every per-agent buffer for `num_agents` agents over the horizontal bounds (a new scenario).
  void Resize(int num_agents, const Eigen::Vector2d& bounds_min, const Eigen::Vector2d& bounds_max);
  // An episode's start: every diagnosis, schedule, motion and strategy reset (stopped for an
  // agent that starts arrived), the override count zeroed.
  void Reset(const WorldState& state);
  // Agent i before the simulator step: true when its override runs (it has not arrived and its
  // schedule is active), with the override's action in `action`: the goal's bearing while it
  // approaches a visible goal, else the first strategy's heading that has one.
  bool Override(int i, const WorldState& state, const VisitMemory& memory, Eigen::Vector3d* action);
  // After the simulator step: every strategy sees the new scans.
  void Observe(const WorldState& state);
  // Agent i after the step, `memory` already holding its new position and `moved` (m) its
  // horizontal displacement: the recent-motion average, the diagnosis (stopped for an arrived
  // agent), the schedule (trigger, hold, approach, release) and, on a trigger, the first
  // strategy's heading. True if the diagnosis triggered at this step.
  bool Diagnose(int i, const WorldState& state, const VisitMemory& memory, const Eigen::Vector2d& moved);

  // Agent i's trace, read from its diagnosis, schedule and heading.
  InterventionTrace trace(int i) const;
  // The scored escape's candidates last chosen for agent i.
  const EscapeChoice& escape(int i) const;
  // Agent i's sensed map; nullptr without a planner.
  const SensedMap* sensed_map(int i) const;
  // Agent-steps with the override since the last Reset.
  int override_steps() const { return override_steps_; }

 private:
  InterventionConfig config_;
  int window_;
  SimConfig sim_;
  std::unique_ptr<PlannedEscape> planned_;          // with config.planner
  std::unique_ptr<ScoredEscape> scored_;            // always
  std::vector<EscapeStrategy*> strategies_;         // in the order they are asked
  std::vector<DiagnosisMonitor> diagnoses_;         // (N)
  std::vector<OverrideSchedule> schedules_;         // (N)
  std::vector<Eigen::Vector2d> motion_;             // (N) decayed mean displacement per step, m
  std::vector<EscapeHeading> headings_;             // (N) the heading each override flies
  int override_steps_ = 0;
};

}  // namespace coopnav
