// When the override of S8 runs, per agent: the trigger, the timer (duration) and cooldown, the
// graded levels, the task-aware hold and release, and the approach of a visible goal.
// docs/intervention.md, "Override schedule".
//
//   each step, after the diagnosis: triggered = schedule.Step({distance, condition, visible, ready});
//   active() = the next action is overridden; approaching() = it flies the goal's bearing.
#pragma once

#include <optional>

namespace coopnav {

// Approach (ours): a goal in sight releases the override only once the policy's own reading of
// the goal's 45-degree sector is at least min(clearance, goal distance); until then the override
// flies the goal's bearing (a door's frame fills the goal's sector as the UAV nears it).
struct ApproachConfig {
  double clearance = 4.0;  // m
};

struct ScheduleConfig {
  int duration = 15;                    // steps an override lasts (per level)
  int cooldown = 10;                    // steps after an override before the next trigger
  // Graded: a trigger that follows the previous one without escalation_progress metres of best
  // goal distance gained lasts one more duration, up to max_level durations.
  int max_level = 4;
  double escalation_progress = 1.0;     // m
  bool release_on_goal_visible = true;  // after min_override steps, the goal in sight ends the override
  int min_override = 5;                 // steps
  bool hold_until_goal_visible = true;  // the timer does not run out while the goal is hidden...
  int max_override = 150;               // ...for at most this many steps in all
  // Graded release (ours): a release of level L waits min_override + (L - 1) duration steps.
  bool graded_release = false;
  // Line of sight (ours): a ray without a return is free to the full LiDAR range, so a goal
  // beyond the range can be in sight.
  bool sight_beyond_range = false;
  std::optional<ApproachConfig> approach;  // absent = a goal in sight releases at once
};

// What the schedule is told after each step.
struct ScheduleInput {
  double distance = 0.0;       // m, goal distance
  bool condition = false;      // a diagnosis condition holds and triggering is allowed
  bool goal_visible = false;   // an override ran and the goal is in line of sight
  bool release_ready = false;  // goal_visible and the approach's sector reading holds
};

class OverrideSchedule {
 public:
  // `enabled` = the override runs (InterventionConfig::enabled); off, the timer still paces
  // the diagnosis penalty (one trigger per duration + cooldown) but nothing is overridden.
  OverrideSchedule(const ScheduleConfig& config, bool enabled);

  void Reset();
  // After each step. True when the diagnosis triggers at this step (penalty due; the override
  // starts at the next step when enabled).
  bool Step(const ScheduleInput& in);
  // The agent arrived: no further trigger or override.
  void Stop();
  // Ends a running override (its cooldown starts).
  void Release();
  // The timer alone, as Step runs it before the release rules: a running override counts down
  // (or, with `hold`, does not expire before max_override), then the cooldown, then a trigger
  // when `condition` holds. True on a trigger.
  bool Advance(double distance, bool condition, bool hold);

  // True while the next action is to be overridden.
  bool active() const { return enabled_ && timer_ > 0; }
  // The running override flies the goal's bearing (a visible goal not yet released; approach).
  bool approaching() const { return approaching_; }
  int timer() const { return timer_; }
  int cooldown() const { return cooldown_; }
  int level() const { return level_; }                 // escalation level of the current or last override
  int overridden_steps() const { return elapsed_; }    // steps into the current override

 private:
  ScheduleConfig config_;
  bool enabled_;
  int timer_ = 0, cooldown_ = 0;
  bool stopped_ = false;
  bool approaching_ = false;
  int level_ = 0;
  int elapsed_ = 0;
  double best_at_trigger_ = 0.0;  // m, best goal distance at the last trigger
  double best_distance_ = 0.0;    // m, best goal distance so far
};

}  // namespace coopnav
