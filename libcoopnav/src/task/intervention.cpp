#include "coopnav/task/intervention.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "coopnav/core/error.hpp"
#include "coopnav/env/world.hpp"
#include "coopnav/obs/omega.hpp"
#include "coopnav/task/sensed_map.hpp"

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

LocalOptimaFlags DiagnoseLocalOptima(const WindowSummary& w, const InterventionConfig& c, double rho_target) {
  LocalOptimaFlags f;
  if (!w.full) return f;
  f.hover = w.span < c.hover_span;
  f.repeat = w.unique_ratio < rho_target;
  f.block = w.distance < c.block_distance && w.mean_progress < c.min_progress && w.mean_goal_reading < c.block_reading;
  f.wander = w.distance > c.wander_distance && w.mean_progress < c.min_progress && w.span > c.wander_span;
  f.stall = c.stall && w.mean_progress < c.min_progress;
  return f;
}

bool TriggerAllowed(double distance, double r_goal, const InterventionConfig& c) {
  return distance > r_goal + c.goal_margin;
}

double DirectionalClearance(const float* ranges, int num_rays, double angle, double half_width,
                            double contact_half_width, double no_return) {
  const double contact = contact_half_width > 0.0 ? std::min(contact_half_width, half_width) : half_width;
  const double margin = half_width - contact;
  double m = std::numeric_limits<double>::infinity();
  for (int i = 0; i < num_rays; ++i) {
    const double delta = std::remainder(kTwoPi * i / num_rays - angle, kTwoPi);
    if (std::abs(delta) >= kTwoPi / 4) continue;
    const double r = ranges[i];
    // A hit counts inside the full corridor only if passing it would bring the UAV more than the
    // margin (half_width - contact_half_width) closer than it is now; the body's own width always.
    const double width = std::min(half_width, std::max(contact, r - margin));
    if (r * std::abs(std::sin(delta)) < width) m = std::min(m, r >= no_return ? no_return : r * std::cos(delta));
  }
  return std::isfinite(m) ? m : 0.0;
}

bool GoalInSight(const float* ranges, int num_rays, double lidar_range, const Eigen::Vector2d& to_goal,
                 const InterventionConfig& c) {
  const double no_return = c.sight_beyond_range ? lidar_range : std::numeric_limits<double>::infinity();
  return DirectionalClearance(ranges, num_rays, std::atan2(to_goal.y(), to_goal.x()), c.half_width,
                              c.contact_half_width, no_return) >= std::min(to_goal.norm(), lidar_range);
}

void PassageSectors(const float* ranges, int num_rays, double lidar_range, double half_width, float* out,
                    std::vector<Eigen::Vector2d>* points) {
  points->clear();
  for (int i = 0; i < num_rays; ++i) {
    if (ranges[i] >= lidar_range) continue;
    const double a = kTwoPi * i / num_rays;
    points->emplace_back(ranges[i] * std::cos(a), ranges[i] * std::sin(a));
  }
  const double sector = kTwoPi / kNumSectors;
  for (int k = 0; k < kNumSectors; ++k) {
    double best = 0.0;
    for (int j = 0; j < kPassageDirections && best < lidar_range; ++j) {
      const double angle = sector * (k + (j + 0.5) / kPassageDirections);
      const double c = std::cos(angle), s = std::sin(angle);
      double free = lidar_range;
      for (const Eigen::Vector2d& p : *points) {
        const double along = p.x() * c + p.y() * s;
        if (along > 0.0 && along < free && std::abs(p.y() * c - p.x() * s) < half_width) free = along;
      }
      best = std::max(best, free);
    }
    out[k] = static_cast<float>(best / lidar_range);
  }
}

double DirectionalClearance(const float* ranges, int num_rays, double angle, const InterventionConfig& c) {
  return DirectionalClearance(ranges, num_rays, angle, c.half_width, c.contact_half_width);
}

void OpeningDirections(const float* ranges, int num_rays, double depth, double min_width, std::vector<double>* angles) {
  angles->clear();
  int start = -1;  // a ray with a return nearer than depth: runs of deep rays begin after it
  for (int i = 0; i < num_rays && start < 0; ++i)
    if (ranges[i] < depth) start = i;
  if (start < 0) return;  // open all round
  const auto hit = [&](int ray) {
    const double a = kTwoPi * ray / num_rays;
    return Eigen::Vector2d(ranges[ray] * std::cos(a), ranges[ray] * std::sin(a));
  };
  for (int i = 1; i < num_rays;) {
    if (ranges[(start + i) % num_rays] < depth) {
      ++i;
      continue;
    }
    int length = 0;
    while (i + length < num_rays && ranges[(start + i + length) % num_rays] >= depth) ++length;
    const int first = (start + i) % num_rays;
    const Eigen::Vector2d a = hit((start + i - 1) % num_rays), b = hit((start + i + length) % num_rays);
    if ((a - b).norm() >= min_width) {
      const Eigen::Vector2d middle = 0.5 * (a + b);
      double angle = std::atan2(middle.y(), middle.x());
      if (angle < 0.0) angle += kTwoPi;
      // A run wider than half a turn (open space beside a wall) has its chord behind the UAV:
      // fly the middle of the run instead.
      const double into_run = std::remainder(angle - kTwoPi * first / num_rays, kTwoPi);
      if (into_run < 0.0 || into_run > kTwoPi * (length - 1) / num_rays)
        angle = std::fmod(kTwoPi * (first + 0.5 * (length - 1)) / num_rays, kTwoPi);
      angles->push_back(angle);
    }
    i += length;
  }
}

void ChooseEscapeDirection(const Eigen::Vector2d& position, const VisitMemory& memory, const float* ranges,
                           int num_rays, double lidar_range, const Eigen::Vector2d& recent_motion,
                           const InterventionConfig& c, EscapeChoice* choice, const Eigen::Vector2d& goal_direction) {
  COOPNAV_THROW_UNLESS(c.num_candidates >= 1, "intervention: num_candidates must be >= 1");
  choice->candidates.resize(c.num_candidates);
  const double motion_norm = recent_motion.norm();
  const double goal_norm = goal_direction.norm();
  // Clearance, novelty and penalty of the candidate flying `e.angle`.
  const auto assess = [&](EscapeCandidate& e, double half_width) {
    const Eigen::Vector2d dir(std::cos(e.angle), std::sin(e.angle));
    e.clearance = DirectionalClearance(ranges, num_rays, e.angle, half_width, c.contact_half_width);
    // Novelty of the cells ahead. A cell behind the first obstacle cannot be reached along this
    // direction, so it counts as nothing new rather than as an unexplored promise.
    double novelty = 0.0;
    int probes = 0, revisits = 0;
    for (double s = c.probe_near; s <= c.probe_far + 1e-9; s += c.probe_step) {
      ++probes;
      const Eigen::Vector2d p = position + s * dir;
      if (s > e.clearance || !memory.Contains(p)) {
        ++revisits;  // unreachable counts against the direction like a revisit
        continue;
      }
      const int count = ProbeCount(memory, p, c.probe_radius);
      novelty += CountNovelty(count);
      revisits += count > 0 ? 1 : 0;
    }
    e.novelty = probes > 0 ? novelty / probes : 0.0;
    const double backtrack = motion_norm > kMinMotion ? std::max(0.0, -dir.dot(recent_motion) / motion_norm) : 0.0;
    const double regress = goal_norm > kMinMotion ? std::max(0.0, -dir.dot(goal_direction) / goal_norm) : 0.0;
    e.penalty = backtrack + (probes > 0 ? static_cast<double>(revisits) / probes : 0.0) + c.goal_regress * regress;
  };
  int blocked = 0;
  for (int k = 0; k < c.num_candidates; ++k) {
    EscapeCandidate& e = choice->candidates[k];
    e.angle = kTwoPi * k / c.num_candidates;
    assess(e, c.half_width);
    blocked += e.clearance < c.dead_end_clearance ? 1 : 0;
  }
  // The dead-end test counts the uniform candidates only, with or without openings.
  choice->num_blocked = blocked;
  choice->dead_end = blocked >= c.dead_end_count;
  if (c.openings) {
    // An opening's corridor: the body and the filter's margin when opening_half_width is set.
    const double opening_half_width = c.opening_half_width > 0.0 ? c.opening_half_width : c.half_width;
    OpeningDirections(ranges, num_rays, std::min(c.opening_depth, lidar_range), 2.0 * opening_half_width,
                      &choice->openings);
    for (const double angle : choice->openings) {
      // Only openings on the goal's side: the uniform directions already cover the way back.
      if (goal_norm > kMinMotion && goal_direction.dot(Eigen::Vector2d(std::cos(angle), std::sin(angle))) < 0.0) continue;
      choice->candidates.emplace_back();
      choice->candidates.back().angle = angle;
      assess(choice->candidates.back(), opening_half_width);
    }
  }
  const double w_nu = choice->dead_end ? c.dead_w_novelty : c.w_novelty;
  const double w_cl = choice->dead_end ? c.dead_w_clearance : c.w_clearance;
  const double w_r = choice->dead_end ? c.dead_w_penalty : c.w_penalty;
  const double horizon = std::min(c.clearance_horizon, lidar_range);
  choice->best = 0;
  for (int k = 0; k < static_cast<int>(choice->candidates.size()); ++k) {
    EscapeCandidate& e = choice->candidates[k];
    // Eq. (escape_score): f = w_nu nu + w_cl cl - w_r pen, clearance normalised to [0, 1].
    e.score = w_nu * e.novelty + w_cl * std::min(1.0, e.clearance / horizon) - w_r * e.penalty;
    if (e.score > choice->candidates[choice->best].score) choice->best = k;
  }
}

Eigen::Vector3d OverrideAction(double angle, double z, double hold_z, const InterventionConfig& c) {
  return {c.speed * std::cos(angle), c.speed * std::sin(angle), std::clamp(c.altitude_gain * (hold_z - z), -1.0, 1.0)};
}

LocalOptimaMonitor::LocalOptimaMonitor(const InterventionConfig& config, int window)
    : config_(config), window_(window) {
  COOPNAV_THROW_UNLESS(window >= 2, "intervention: window must be >= 2 steps, got " << window);
  distances_.reserve(window + 1);
  readings_.reserve(window + 1);
}

void LocalOptimaMonitor::Reset() {
  distances_.clear();
  readings_.clear();
  flags_ = LocalOptimaFlags{};
  summary_ = WindowSummary{};
  timer_ = cooldown_ = 0;
  escape_angle_ = 0.0;
  stopped_ = false;
  level_ = elapsed_ = 0;
  best_at_trigger_ = best_distance_ = std::numeric_limits<double>::infinity();
}

bool LocalOptimaMonitor::Update(double distance, double goal_reading, const VisitMemory& memory, double r_goal,
                                bool hold) {
  if (static_cast<int>(distances_.size()) >= window_) {
    distances_.erase(distances_.begin());
    readings_.erase(readings_.begin());
  }
  distances_.push_back(distance);
  readings_.push_back(goal_reading);
  const int n = static_cast<int>(distances_.size());
  summary_.full = n >= window_ && memory.window_size() >= window_;
  summary_.span = memory.Span();
  summary_.unique_ratio = memory.UniqueRatio();
  summary_.mean_progress = n > 1 ? (distances_.front() - distances_.back()) / (n - 1) : 0.0;
  double sum = 0.0;
  for (double r : readings_) sum += r;
  summary_.mean_goal_reading = sum / n;
  summary_.distance = distance;
  flags_ = DiagnoseLocalOptima(summary_, config_, memory.config().rho_target);

  best_distance_ = std::min(best_distance_, distance);
  if (stopped_) return false;
  if (timer_ > 0) {
    ++elapsed_;
    if (timer_ == 1 && hold && config_.enabled && elapsed_ < config_.max_override) return false;  // held
    if (--timer_ == 0) cooldown_ = config_.cooldown;
    return false;
  }
  if (cooldown_ > 0) {
    --cooldown_;
    return false;
  }
  if (!flags_.Any() || !TriggerAllowed(distance, r_goal, config_)) return false;
  // With the intervention disabled the timer still paces the penalty, so a stuck agent pays
  // w_opt once per duration + cooldown rather than every step.
  // Graded: no real progress since the last trigger means the last escape was too short.
  const bool progressed = best_distance_ < best_at_trigger_ - config_.escalation_progress;
  level_ = (level_ == 0 || progressed) ? 1 : std::min(level_ + 1, std::max(1, config_.max_level));
  best_at_trigger_ = best_distance_;
  timer_ = config_.duration * level_;
  elapsed_ = 0;
  return true;
}

TeamIntervention::TeamIntervention(const InterventionConfig& config, int window, const SimConfig& sim)
    : config_(config), window_(window), sim_(sim) {}
TeamIntervention::~TeamIntervention() = default;
TeamIntervention::TeamIntervention(TeamIntervention&&) noexcept = default;
TeamIntervention& TeamIntervention::operator=(TeamIntervention&&) noexcept = default;

void TeamIntervention::Resize(int n, const Eigen::Vector2d& bounds_min, const Eigen::Vector2d& bounds_max) {
  maps_.clear();
  if (config_.plan_cell > 0.0) maps_.assign(n, SensedMap(bounds_min, bounds_max, config_));
  monitors_.assign(n, LocalOptimaMonitor(config_, window_));
  motion_.assign(n, Eigen::Vector2d::Zero());
  approaching_.assign(n, 0);
  dead_end_.assign(n, 0);
  escapes_.assign(n, EscapeChoice{});
}

void TeamIntervention::Reset(const WorldState& s) {
  const int n = s.num_agents();
  for (int i = 0; i < n; ++i) {
    monitors_[i].Reset();
    if (!maps_.empty()) {
      maps_[i].Reset();
      IntegrateScan(i, s);
    }
    motion_[i].setZero();
    approaching_[i] = 0;
    dead_end_[i] = 0;
    // No escape chosen yet this episode (each choice is made afresh when an override starts);
    // the buffers keep their capacity, so the first choice of an episode allocates nothing.
    EscapeChoice& e = escapes_[i];
    e.candidates.clear();
    e.openings.clear();
    e.best = 0;
    e.dead_end = false;
    e.num_blocked = 0;
    if (s.arrived[i]) monitors_[i].Stop();
  }
  override_steps_ = 0;
}

const SensedMap* TeamIntervention::sensed_map(int i) const { return maps_.empty() ? nullptr : &maps_[i]; }

void TeamIntervention::IntegrateScan(int i, const WorldState& s) {
  teammates_.clear();
  if (config_.plan_skip_teammates)
    for (int j = 0; j < s.num_agents(); ++j)
      if (j != i) teammates_.push_back(s.position[j].head<2>());
  // 0.1 m beyond the body: the LiDAR's range noise and a return at the sphere's horizontal edge.
  maps_[i].Integrate(s.position[i].head<2>(), s.lidar_ranges.row(i).data(), sim_.lidar.num_rays, sim_.lidar.range,
                     teammates_, sim_.uav.radius + 0.1);
}

void TeamIntervention::IntegrateScans(const WorldState& s) {
  for (std::size_t i = 0; i < maps_.size(); ++i)
    if (!s.arrived[i]) IntegrateScan(static_cast<int>(i), s);
}

bool TeamIntervention::PlanEscape(int i, const WorldState& s, bool replan) {
  const std::optional<double> bearing =
      maps_[i].PlanBearing(s.position[i].head<2>(), s.goal[i].head<2>(), s.lidar_ranges.row(i).data(),
                           sim_.lidar.num_rays, sim_.lidar.range, replan);
  if (bearing) monitors_[i].set_escape_angle(*bearing);
  return bearing.has_value();
}

void TeamIntervention::ChooseEscape(int i, const WorldState& s, const VisitMemory& memory) {
  ChooseEscapeDirection(s.position[i].head<2>(), memory, s.lidar_ranges.row(i).data(), sim_.lidar.num_rays,
                        sim_.lidar.range, motion_[i], config_, &escapes_[i], (s.goal[i] - s.position[i]).head<2>());
  monitors_[i].set_escape_angle(escapes_[i].angle());
  dead_end_[i] = escapes_[i].dead_end ? 1 : 0;
}

bool TeamIntervention::Override(int i, const WorldState& s, const VisitMemory& memory, Eigen::Vector3d* action) {
  const InterventionConfig& ic = config_;
  dead_end_[i] = 0;
  if (s.arrived[i] || !monitors_[i].active()) return false;
  ++override_steps_;
  // Approaching a visible goal (approach_clearance): its bearing. Otherwise re-score when the
  // chosen way has closed (a wall, or another UAV, came into it), or at every step with
  // hysteresis.
  if (approaching_[i]) {
    const Eigen::Vector3d to_goal = s.goal[i] - s.position[i];
    monitors_[i].set_escape_angle(std::atan2(to_goal.y(), to_goal.x()));
  } else if (!maps_.empty() && PlanEscape(i, s, /*replan=*/false)) {
    // The planned escape follows its path (replanning every plan_every steps).
  } else if (DirectionalClearance(s.lidar_ranges.row(i).data(), sim_.lidar.num_rays, monitors_[i].escape_angle(),
                                  ic) < ic.replan_clearance) {
    ChooseEscape(i, s, memory);
  } else if (ic.rescore_each_step) {
    const double current = monitors_[i].escape_angle();
    ChooseEscape(i, s, memory);
    int k_current = 0;
    double best_gap = 1e300;
    const EscapeChoice& escape = escapes_[i];
    for (int k = 0; k < static_cast<int>(escape.candidates.size()); ++k) {
      const double gap = std::abs(std::remainder(escape.candidates[k].angle - current, 2.0 * M_PI));
      if (gap < best_gap) best_gap = gap, k_current = k;
    }
    // Keep the way flown: the candidate nearest to it (the same uniform direction, or the
    // opening it flies, whose direction turns as the UAV nears it).
    if (escape.candidates[escape.best].score < escape.candidates[k_current].score + ic.switch_margin)
      monitors_[i].set_escape_angle(escape.candidates[k_current].angle);
  }
  *action = OverrideAction(monitors_[i].escape_angle(), s.position[i].z(), sim_.uav.takeoff_z, ic);
  return true;
}

bool TeamIntervention::Diagnose(int i, const WorldState& s, const VisitMemory& memory, const Eigen::Vector2d& moved) {
  const InterventionConfig& ic = config_;
  motion_[i] = ic.motion_decay * motion_[i] + (1.0 - ic.motion_decay) * moved;
  if (s.arrived[i]) {
    monitors_[i].Stop();
    return false;
  }
  const Eigen::Vector3d to_goal = s.goal[i] - s.position[i];
  const double d = to_goal.norm();
  const float* ranges = s.lidar_ranges.row(i).data();
  const int k = SectorOfDirection(to_goal.x(), to_goal.y());
  // Line of sight to the goal: the body corridor towards it is free up to the goal (or the
  // LiDAR range). Only needed while an override runs.
  const bool goal_visible =
      monitors_[i].active() && GoalInSight(ranges, sim_.lidar.num_rays, sim_.lidar.range, to_goal.head<2>(), ic);
  // With approach_clearance, a visible goal releases only once the policy's own reading of
  // its sector is clear for that far (or to the goal); until then the override flies the
  // goal's bearing.
  const bool release_ready = goal_visible && s.lidar_sectors(i, k) * sim_.lidar.range >=
                                                 std::min(ic.approach_clearance, to_goal.head<2>().norm());
  const bool hold = ic.hold_until_goal_visible && monitors_[i].active() && !release_ready;
  const bool triggered = monitors_[i].Update(d, s.lidar_sectors(i, k), memory, sim_.uav.r_goal, hold);
  // The planned escape when the agent's map shows a way, else the scored one.
  if (triggered && ic.enabled && !(!maps_.empty() && PlanEscape(i, s, /*replan=*/true))) ChooseEscape(i, s, memory);
  // With graded_release, an override that follows one without progress (level > 1) runs
  // `duration` more steps per level before a visible goal can release it.
  const int minimum = ic.min_override + (ic.graded_release ? ic.duration * (monitors_[i].level() - 1) : 0);
  const bool past_minimum = !triggered && monitors_[i].active() && monitors_[i].overridden_steps() >= minimum;
  approaching_[i] = past_minimum && goal_visible && !release_ready;
  // Task-aware release: the goal in line of sight means the policy can take over again.
  if (past_minimum && ic.release_on_goal_visible && release_ready) monitors_[i].Release();
  return triggered;
}

}  // namespace coopnav
