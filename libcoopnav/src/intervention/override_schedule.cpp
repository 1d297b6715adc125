#include "coopnav/intervention/override_schedule.hpp"

#include <algorithm>
#include <limits>

namespace coopnav {

OverrideSchedule::OverrideSchedule(const ScheduleConfig& config, bool enabled) : config_(config), enabled_(enabled) {
  Reset();
}

void OverrideSchedule::Reset() {
  timer_ = cooldown_ = 0;
  stopped_ = false;
  approaching_ = false;
  level_ = elapsed_ = 0;
  best_at_trigger_ = best_distance_ = std::numeric_limits<double>::infinity();
}

void OverrideSchedule::Stop() {
  timer_ = 0;
  cooldown_ = 0;
  stopped_ = true;
  approaching_ = false;
}

void OverrideSchedule::Release() {
  if (timer_ > 0) {
    timer_ = 0;
    cooldown_ = config_.cooldown;
  }
}

bool OverrideSchedule::Advance(double distance, bool condition, bool hold) {
  best_distance_ = std::min(best_distance_, distance);
  if (stopped_) return false;
  if (timer_ > 0) {
    ++elapsed_;
    if (timer_ == 1 && hold && enabled_ && elapsed_ < config_.max_override) return false;  // held
    if (--timer_ == 0) cooldown_ = config_.cooldown;
    return false;
  }
  if (cooldown_ > 0) {
    --cooldown_;
    return false;
  }
  if (!condition) return false;
  // Graded: no real progress since the last trigger means the last escape was too short.
  const bool progressed = best_distance_ < best_at_trigger_ - config_.escalation_progress;
  level_ = (level_ == 0 || progressed) ? 1 : std::min(level_ + 1, std::max(1, config_.max_level));
  best_at_trigger_ = best_distance_;
  timer_ = config_.duration * level_;
  elapsed_ = 0;
  return true;
}

bool OverrideSchedule::Step(const ScheduleInput& in) {
  const bool hold = config_.hold_until_goal_visible && active() && !in.release_ready;
  const bool triggered = Advance(in.distance, in.condition, hold);
  // With graded_release, an override that follows one without progress (level > 1) runs
  // `duration` more steps per level before a visible goal can release it.
  const int minimum = config_.min_override + (config_.graded_release ? config_.duration * (level_ - 1) : 0);
  const bool past_minimum = !triggered && active() && elapsed_ >= minimum;
  approaching_ = past_minimum && in.goal_visible && !in.release_ready;
  // Task-aware release: the goal in line of sight means the policy can take over again.
  if (past_minimum && config_.release_on_goal_visible && in.release_ready) Release();
  return triggered;
}

}  // namespace coopnav
