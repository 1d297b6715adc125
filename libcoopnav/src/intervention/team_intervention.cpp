#include "coopnav/intervention/team_intervention.hpp"

#include <algorithm>
#include <cmath>

#include "coopnav/env/world.hpp"
#include "coopnav/obs/omega.hpp"

namespace coopnav {

TeamIntervention::TeamIntervention(const InterventionConfig& config, int window, const SimConfig& sim)
    : config_(config), window_(window), sim_(sim) {
  if (config_.planner) {
    planned_ = std::make_unique<PlannedEscape>(*config_.planner, sim_);
    strategies_.push_back(planned_.get());
  }
  scored_ = std::make_unique<ScoredEscape>(config_.escape, config_.corridor, sim_.lidar);
  strategies_.push_back(scored_.get());
}
TeamIntervention::~TeamIntervention() = default;
TeamIntervention::TeamIntervention(TeamIntervention&&) noexcept = default;
TeamIntervention& TeamIntervention::operator=(TeamIntervention&&) noexcept = default;

void TeamIntervention::Resize(int n, const Eigen::Vector2d& bounds_min, const Eigen::Vector2d& bounds_max) {
  for (EscapeStrategy* strategy : strategies_) strategy->Resize(n, bounds_min, bounds_max);
  diagnoses_.assign(n, DiagnosisMonitor(config_.diagnosis, window_));
  schedules_.assign(n, OverrideSchedule(config_.schedule, config_.enabled));
  motion_.assign(n, Eigen::Vector2d::Zero());
  headings_.assign(n, EscapeHeading{});
}

InterventionTrace TeamIntervention::trace(int i) const {
  InterventionTrace t;
  t.heading = headings_[i];
  t.flags = diagnoses_[i].flags();
  t.window = diagnoses_[i].summary();
  t.active = schedules_[i].active();
  t.approaching = schedules_[i].approaching();
  t.timer = schedules_[i].timer();
  t.cooldown = schedules_[i].cooldown();
  t.level = schedules_[i].level();
  t.overridden_steps = schedules_[i].overridden_steps();
  return t;
}

void TeamIntervention::Reset(const WorldState& s) {
  for (EscapeStrategy* strategy : strategies_) strategy->Reset(s);
  for (int i = 0; i < s.num_agents(); ++i) {
    diagnoses_[i].Reset();
    schedules_[i].Reset();
    if (s.arrived[i]) schedules_[i].Stop();
    motion_[i].setZero();
    headings_[i] = EscapeHeading{};
  }
  override_steps_ = 0;
}

const EscapeChoice& TeamIntervention::escape(int i) const { return scored_->choice(i); }

const SensedMap* TeamIntervention::sensed_map(int i) const { return planned_ ? &planned_->map(i) : nullptr; }

void TeamIntervention::Observe(const WorldState& s) {
  for (EscapeStrategy* strategy : strategies_) strategy->Observe(s);
}

bool TeamIntervention::Override(int i, const WorldState& s, const VisitMemory& memory, Eigen::Vector3d* action) {
  EscapeHeading& heading = headings_[i];
  heading.dead_end = false;
  if (s.arrived[i] || !schedules_[i].active()) return false;
  ++override_steps_;
  if (schedules_[i].approaching()) {
    const Eigen::Vector3d to_goal = s.goal[i] - s.position[i];
    heading.angle = std::atan2(to_goal.y(), to_goal.x());
  } else {
    const EscapeContext context{i, s, memory, motion_[i]};
    for (EscapeStrategy* strategy : strategies_)
      if (strategy->Follow(context, &heading)) break;
  }
  *action = OverrideAction(heading.angle, s.position[i].z(), sim_.uav.takeoff_z, config_.action);
  return true;
}

bool TeamIntervention::Diagnose(int i, const WorldState& s, const VisitMemory& memory, const Eigen::Vector2d& moved) {
  const double decay = config_.escape.motion_decay;
  motion_[i] = decay * motion_[i] + (1.0 - decay) * moved;
  if (s.arrived[i]) {
    schedules_[i].Stop();
    return false;
  }
  const Eigen::Vector3d to_goal = s.goal[i] - s.position[i];
  const double d = to_goal.norm();
  const float* ranges = s.lidar_ranges.row(i).data();
  const int k = SectorOfDirection(to_goal.x(), to_goal.y());
  // Line of sight to the goal, only needed while an override runs.
  ScheduleInput in;
  in.distance = d;
  in.goal_visible = schedules_[i].active() && InLineOfSight(ranges, sim_.lidar.num_rays, sim_.lidar.range,
                                                            to_goal.head<2>(), config_.corridor,
                                                            config_.schedule.sight_beyond_range);
  // With an approach, a visible goal releases only once the policy's own reading of its sector
  // is clear for that far (or to the goal).
  const double approach = config_.schedule.approach ? config_.schedule.approach->clearance : 0.0;
  in.release_ready = in.goal_visible && s.lidar_sectors(i, k) * sim_.lidar.range >=
                                            std::min(approach, to_goal.head<2>().norm());
  const LocalOptimaFlags& flags = diagnoses_[i].Update(d, s.lidar_sectors(i, k), memory);
  in.condition = flags.Any() && TriggerAllowed(d, sim_.uav.r_goal, config_.diagnosis);
  const bool triggered = schedules_[i].Step(in);
  if (triggered && config_.enabled) {
    const EscapeContext context{i, s, memory, motion_[i]};
    for (EscapeStrategy* strategy : strategies_)
      if (strategy->Start(context, &headings_[i])) break;
  }
  return triggered;
}

}  // namespace coopnav
