// Shared by the intervention tests: synthetic trajectories through one agent's diagnosis and
// schedule, and the scan geometry and escape score called with an intervention config.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "coopnav/core/rng.hpp"
#include "coopnav/env/world.hpp"
#include "coopnav/intervention/team_intervention.hpp"

namespace coopnav::test {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kRGoal = 2.0;

// One agent's diagnosis and its schedule's timer, as TeamIntervention runs them per agent.
struct Monitor {
  Monitor(const InterventionConfig& c, int window)
      : config(c), diagnosis(c.diagnosis, window), schedule(c.schedule, c.enabled) {}
  void Reset() {
    diagnosis.Reset();
    schedule.Reset();
  }
  bool Update(double d, double reading, const VisitMemory& memory, double r_goal, bool hold = false) {
    const LocalOptimaFlags& f = diagnosis.Update(d, reading, memory);
    return schedule.Advance(d, f.Any() && TriggerAllowed(d, r_goal, config.diagnosis), hold);
  }
  const LocalOptimaFlags& flags() const { return diagnosis.flags(); }
  bool active() const { return schedule.active(); }
  int cooldown() const { return schedule.cooldown(); }
  void Release() { schedule.Release(); }

  InterventionConfig config;
  DiagnosisMonitor diagnosis;
  OverrideSchedule schedule;
};

// The scan geometry and the escape score with an intervention config's corridor and sections.
inline double DirectionalClearance(const float* ranges, int n, double angle, const InterventionConfig& c) {
  return coopnav::DirectionalClearance(ranges, n, angle, c.corridor);
}
inline bool GoalInSight(const float* ranges, int n, double range, const Eigen::Vector2d& to, const InterventionConfig& c) {
  return InLineOfSight(ranges, n, range, to, c.corridor, c.schedule.sight_beyond_range);
}
inline void ChooseEscapeDirection(const Eigen::Vector2d& position, const VisitMemory& memory, const float* ranges,
                           int n, double range, const Eigen::Vector2d& motion, const InterventionConfig& c,
                           EscapeChoice* choice, const Eigen::Vector2d& goal = Eigen::Vector2d::Zero()) {
  coopnav::ChooseEscapeDirection(position, memory, ranges, n, range, motion, c.escape.score, c.corridor, choice, goal);
}

struct Sample {
  Eigen::Vector2d p;
  double goal_reading;
};

// Feeds a synthetic trajectory to a fresh memory + monitor; returns the OR of each flag over the
// run and the number of triggers.
struct RunResult {
  LocalOptimaFlags seen;
  int triggers = 0;
  int first_trigger = -1;
};

inline RunResult Run(const std::vector<Sample>& traj, const Eigen::Vector2d& goal, const InterventionConfig& config = {}) {
  MemoryConfig mc;
  VisitMemory memory({0.0, 0.0}, {20.0, 20.0}, mc);
  Monitor monitor(config, mc.window);
  monitor.Reset();
  RunResult r;
  for (std::size_t t = 0; t < traj.size(); ++t) {
    const Eigen::Vector3d p(traj[t].p.x(), traj[t].p.y(), 1.8);
    if (t == 0)
      memory.Reset(p);
    else
      memory.Visit(p);
    const bool trig = monitor.Update((traj[t].p - goal).norm(), traj[t].goal_reading, memory, kRGoal);
    const LocalOptimaFlags& f = monitor.flags();
    r.seen.hover |= f.hover;
    r.seen.repeat |= f.repeat;
    r.seen.block |= f.block;
    r.seen.wander |= f.wander;
    r.seen.stall |= f.stall;
    if (trig) {
      if (r.first_trigger < 0) r.first_trigger = static_cast<int>(t);
      ++r.triggers;
    }
  }
  return r;
}

inline std::vector<Sample> Straight() {
  std::vector<Sample> t;
  for (int i = 0; i < 80; ++i) t.push_back({{1.0 + 0.2 * i, 10.0}, 1.0});
  return t;
}

// Exact ranges of 500 rays from the origin to a wall x = 2 (y in [-8, 8]) with a door at
// y in [door_low, door_high], everything else free within 12 m.
inline std::vector<float> DoorRanges(double door_low, double door_high) {
  std::vector<float> r(500, 12.0f);
  for (int i = 0; i < 500; ++i) {
    const double a = 2 * kPi * i / 500;
    if (std::cos(a) <= 1e-9) continue;
    const double d = 2.0 / std::cos(a), y = d * std::sin(a);
    if (d < 12.0 && std::abs(y) <= 8.0 && (y < door_low || y > door_high)) r[i] = static_cast<float>(d);
  }
  return r;
}
// A visit memory over [-10, 10]^2 that has seen only the origin.
inline VisitMemory FreshMemoryAtOrigin() {
  VisitMemory memory({-10.0, -10.0}, {10.0, 10.0}, MemoryConfig{});
  memory.Reset(Eigen::Vector3d(0, 0, 1.8));
  return memory;
}


// A hand-made scan of a UAV at `p` in a dead end open towards -x: a wall 0.8 m ahead of `pocket`
// (+x) and walls 0.8 m to either side from 3 m behind it to that front wall; `open`: no returns
// at all (the UAV has left the structure). Fills agent 0's ranges and sector readings of `s`.
inline void PocketScan(const Eigen::Vector2d& p, const Eigen::Vector2d& pocket, bool open, const SimConfig& sim,
                WorldState* s) {
  const int rays = sim.lidar.num_rays;
  s->lidar_ranges.resize(1, rays);
  s->lidar_sectors.setOnes(1, kNumSectors);
  const Eigen::Vector2d q = p - pocket;  // the UAV in the pocket's frame
  for (int j = 0; j < rays; ++j) {
    const double a = 2.0 * kPi * j / rays, c = std::cos(a), sn = std::sin(a);
    double r = sim.lidar.range;
    if (!open) {
      if (c > 0.0) r = std::min(r, (0.8 - q.x()) / c);
      for (const double wall_y : {-0.8, 0.8}) {
        const double t = (wall_y - q.y()) / sn;
        const double x = q.x() + t * c;
        if (t > 0.0 && x >= -3.0 && x <= 0.8) r = std::min(r, t);
      }
    }
    s->lidar_ranges(0, j) = static_cast<float>(r);
    const int k = j * kNumSectors / rays;
    s->lidar_sectors(0, k) = std::min(s->lidar_sectors(0, k), static_cast<float>(r / sim.lidar.range));
  }
}


// Exact ranges of 500 rays from the origin to the walls y = north (if > 0) and x = -west (if > 0),
// capped at 12 m.
inline std::vector<float> WallRanges(double north, double west) {
  std::vector<float> r(500, 12.0f);
  for (int i = 0; i < 500; ++i) {
    const double a = 2 * kPi * i / 500;
    double d = 12.0;
    if (north > 0 && std::sin(a) > 1e-9) d = std::min(d, north / std::sin(a));
    if (west > 0 && std::cos(a) < -1e-9) d = std::min(d, west / -std::cos(a));
    r[i] = static_cast<float>(d);
  }
  return r;
}

}  // namespace coopnav::test