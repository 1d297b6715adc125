// Local-optima diagnosis and execution-level intervention (SPEC S8; paper Section "Local Optima
// Diagnosis and Execution-Level Intervention", eqs. (local_opt) and (escape_score)). Independent
// per agent, no trainable parameters. The four conditions and the escape scoring are pure
// functions; LocalOptimaMonitor adds the per-agent window, timer and cooldown; TeamIntervention
// holds a team's monitors, escapes and maps and applies the override and release rules (NavEnv's
// step calls it).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <vector>

#include "coopnav/env/config.hpp"
#include "coopnav/obs/layout.hpp"
#include "coopnav/obs/memory.hpp"

namespace coopnav {

class SensedMap;    // task/sensed_map.hpp
struct WorldState;  // env/world.hpp

struct InterventionConfig {
  bool enabled = true;             // intervention.enabled (S8); off = diagnose and penalise only
  // Conditions over the last W steps (W = MemoryConfig::window).
  double hover_span = 0.8;         // m, C_hover: span below this
  double block_distance = 4.0;     // m, C_block: goal closer than this
  double min_progress = 0.02;      // m/step, C_block and C_wander: mean progress below this
  double block_reading = 0.25;     // C_block: mean normalised reading towards the goal below this
  double wander_distance = 8.0;    // m, C_wander: goal farther than this
  double wander_span = 4.0;        // m, C_wander: span above this
  // C_stall (ours, not S8; off by default): mean progress below min_progress at any goal distance
  // and span. S8 leaves a gap: a UAV circling 1-2 m across (above hover_span) 4-8 m from its goal
  // (beyond C_block, short of C_wander) through few cells (C_repeat counts cell entries, so
  // two or three cells flown in turn keep rho >= 0.35) is seen by no condition and can circle
  // behind a wall for the whole episode (docs/task.md, docs/notebook.md "Training variety").
  bool stall = false;
  double goal_margin = 0.5;        // m, trigger only when d > r_goal + goal_margin (d_min)
  int duration = 15;               // steps the override lasts
  int cooldown = 10;               // steps after an override before the next trigger
  // Escape direction, eq. (escape_score).
  int num_candidates = 16;         // horizontal directions phi_k = 2 pi k / 16
  double probe_near = 1.0;         // m, first novelty probe along the direction
  double probe_far = 4.0;          // m, last novelty probe
  double probe_step = 1.0;         // m, spacing of the probes
  // A probe reads the most-visited cell under a disk of this radius (centre and 8 points on the
  // rim), not just the cell of its centre: a path flown along a cell boundary must not look new
  // from 0.2 m beside it. 0 = the centre cell only.
  double probe_radius = 0.45;      // m
  double half_width = 0.5;         // m, UAV radius + margin: the corridor a direction's clearance is measured in
  // Corridor width for LiDAR hits near the UAV: a hit inside the half_width corridor blocks a
  // direction only if flying past it would bring the UAV more than the margin (half_width -
  // contact_half_width) closer to it than it is now, or within contact_half_width of it (the body
  // would touch it; set it to the UAV radius, 0.3 m). Without this, a UAV grazing a wall reads ~0 m
  // clearance along and away from the wall (the wall beside it is inside every such corridor at
  // along-track ~0) but 0.3 m straight into it, so in a corner the escape flew into the wall and
  // stayed there (docs/notebook.md, "Full curriculum", item 14). 0 = off: half_width for every hit
  // (the rule of every run before that item; the default, so earlier results reproduce).
  double contact_half_width = 0.0;  // m; values above half_width act as half_width
  double w_novelty = 1.0;          // w_nu
  double w_clearance = 1.0;        // w_cl (clearance normalised by the LiDAR range)
  double w_penalty = 0.5;          // w_r
  double dead_end_clearance = 1.5;  // m, a candidate with less clearance is "blocked"
  int dead_end_count = 11;          // >= this many blocked candidates = dead end
  double dead_w_novelty = 0.2;     // clearance-dominant weights of the dead-end mode
  double dead_w_clearance = 2.0;
  double dead_w_penalty = 0.0;
  double replan_clearance = 1.0;   // m, re-score during an override when the chosen way closes
  // Clearance beyond this counts as fully clear: an escape needs room for the next few metres,
  // not the longest ray, so a long corridor back along the visited approach does not outscore
  // novel directions just by being long (docs/task.md, "Scripted policies and the intervention").
  double clearance_horizon = 4.0;  // m
  // Graded intervention: a trigger that follows the previous one without the goal distance
  // having improved by escalation_progress lasts one more `duration` (up to max_level).
  int max_level = 4;
  double escalation_progress = 1.0;  // m
  // Task-aware release: after min_override steps the override ends as soon as the goal is in
  // line of sight (DirectionalClearance towards the goal reaches the goal distance).
  bool release_on_goal_visible = true;
  int min_override = 5;            // steps
  // Task-aware hold: when the graded duration runs out while the goal is still hidden, the
  // override goes on (the policy would fly straight back into the structure it escaped) until
  // the goal comes into line of sight, for at most max_override steps in all.
  bool hold_until_goal_visible = true;
  int max_override = 150;          // steps
  // Line of sight to a goal beyond the LiDAR range (ours; off by default so every earlier run
  // reproduces). Off: the corridor's clearance must reach the LiDAR range, which it never does
  // for a free corridor (a ray delta off its axis that hits nothing adds range * cos(delta) <
  // range), so a goal farther than the range was never in sight and every override of a UAV far
  // from its goal was held to max_override. On: a ray without a return counts as free to the full
  // range (docs/task.md, "Release and hold").
  bool sight_beyond_range = false;
  // Opening candidates (ours; off by default): besides the num_candidates uniform directions, the
  // escape scores one direction per opening of the LiDAR scan, the middle of the chord between
  // the returns that bound a run of rays reaching opening_depth or farther, when the chord is wide
  // enough for the body corridor (2 half_width) and the opening lies on the goal's side. With 16 directions 22.5 degrees apart a 1.4 m door
  // 3 m away lies in no candidate's corridor, and the 4 m clearance horizon scores the wall beside
  // it as open as the door, so the escape flew along walls past their doors (docs/task.md).
  bool openings = false;
  double opening_depth = 6.0;      // m, capped at the LiDAR range
  // The body corridor of the opening candidates (ours; 0 = half_width, as before the field): with
  // half_width 0.5 m (radius + 0.2 m) a 1.2 m door leaves 0.1 m of slack, so a UAV 0.2 m off its
  // middle read the door blocked 1.9 m before it and turned along the wall (maze_mix). The safety
  // filter keeps the body off the frame, so radius + the filter's margin is enough.
  double opening_half_width = 0.0;  // m
  // Approach (ours; 0 = off, so every earlier run reproduces): a goal in sight releases the
  // override only once the policy's own reading of the goal's sector (the 45-degree minimum its
  // observation holds) is at least min(approach_clearance, goal distance); until then the
  // override flies the goal's bearing. A 1.4 m door 1 m ahead fills the goal's sector with its frame, so the policy reads
  // a wall where the way is and turned back at every release (docs/task.md, "Release and hold").
  double approach_clearance = 0.0;  // m
  // Planned escape (ours; 0 = off, so every earlier run reproduces): the override flies the
  // first metres of the cheapest path to the goal on the UAV's own map of its returns (SensedMap,
  // task/sensed_map.hpp; unseen cells free) instead of the best direction of eq. (escape_score),
  // which stays the fallback when the map shows no path. The escape of S8 sees only the current
  // scan, so in a slalom it flew back through the gap it came from once the wall behind it was
  // out of sight (maze_02; docs/task.md, "Planned escape").
  double plan_cell = 0.0;         // m, edge of a map cell; 0 = off
  double plan_clearance = 0.35;   // m, entering a cell nearer a return costs 20 m extra (radius + filter margin)
  double plan_margin = 1.0;       // m, nearer a return than this a cell costs up to twice its length (centre of corridors); in [plan_clearance, 64 plan_cell]
  double plan_lookahead = 2.0;    // m, how far along the path the override aims
  int plan_every = 5;             // steps between replans while an override follows a path
  // Teammates off the map (ours; off by default, so every earlier run reproduces): returns within
  // the UAV radius + 0.1 m of another UAV's position (known to the team, as the safety filter's
  // agent constraints use it) do not enter the sensed map. Without it a teammate is mapped as a
  // wall where it stood: two UAVs meeting head-on in a symmetric corridor each planned back from
  // the other, then forward once their cells were seen through, and repeated that for the rest of
  // the episode (maze_03 pair p2 without start jitter; docs/task.md, "Planned escape").
  bool plan_skip_teammates = false;
  // Graded release (ours; off by default): a visible goal releases an override of escalation
  // level L only after min_override + (L - 1) * duration steps. Without it the release makes the
  // graded duration moot in open space: a policy that flies into a corner away from a goal 50 m
  // off was released after 5 steps at every trigger and flew back (maze_07, stall.json s2).
  bool graded_release = false;
  // Re-score the candidates at every overridden step; switch when another direction beats the
  // current one by switch_margin (hysteresis against dithering).
  bool rescore_each_step = true;
  double switch_margin = 0.15;
  // Override action.
  double speed = 0.8;              // fraction of full horizontal speed
  double altitude_gain = 1.0;      // vertical action per metre of altitude error, clipped to [-1, 1]
  // "Recent mean motion" of the backtracking penalty: an exponential average of the per-step
  // displacement with this decay, so that it still points the way the agent came after 30 steps
  // of hovering against a wall (a plain window displacement would be ~0 exactly then).
  double motion_decay = 0.95;
  // Task term of pen: moving away from the goal, max(0, -cos(phi_k, goal direction)), weighted
  // by this inside pen (so w_r scales it, and the dead-end mode, w_r = 0, ignores it). The escape
  // is to get round the structure, not to flee the goal.
  double goal_regress = 1.0;
};

struct LocalOptimaFlags {
  bool hover = false;
  bool repeat = false;
  bool block = false;
  bool wander = false;
  bool stall = false;  // InterventionConfig::stall
  bool Any() const { return hover || repeat || block || wander || stall; }
};

// What the diagnosis sees of the last W steps.
struct WindowSummary {
  bool full = false;            // W steps recorded; no condition holds before
  double span = 0.0;            // m
  double unique_ratio = 1.0;    // rho
  double mean_progress = 0.0;   // m/step, (d_oldest - d_now) / (steps in the window - 1)
  double mean_goal_reading = 1.0;  // window mean of the normalised reading of the goal's sector
  double distance = 0.0;        // m, current goal distance
};

// Eq. (local_opt): the four conditions of S8 (each false before the window is full).
LocalOptimaFlags DiagnoseLocalOptima(const WindowSummary& window, const InterventionConfig& config, double rho_target);
// Triggering is allowed only outside the goal neighbourhood, d > r_goal + margin.
bool TriggerAllowed(double distance, double r_goal, const InterventionConfig& config);

struct EscapeCandidate {
  double angle = 0.0;      // rad from +x, CCW
  double novelty = 0.0;    // nu: mean 1/sqrt(c + 1) over the probed cells (0 outside the grid)
  double clearance = 0.0;  // m, free length of the half_width corridor along the angle (LiDAR)
  double penalty = 0.0;    // pen: backtracking + revisit fraction + goal_regress * regress, each in [0, 1]
  double score = 0.0;      // f, eq. (escape_score)
};

struct EscapeChoice {
  int best = 0;            // index into candidates
  bool dead_end = false;
  int num_blocked = 0;     // uniform candidates with clearance < dead_end_clearance
  // (num_candidates) uniform directions, then one per opening when InterventionConfig::openings.
  std::vector<EscapeCandidate> candidates;
  std::vector<double> openings;  // every opening of the scan (OpeningDirections), goal side or not
  double angle() const { return candidates.empty() ? 0.0 : candidates[best].angle; }
};

// How far (m) a body of half width `half_width` can fly along `angle` before the first LiDAR hit
// inside its corridor: min over rays within 90 degrees of `angle` whose hit lies less than
// half_width to the side of r cos(delta). With contact_half_width < half_width, a hit counts only
// if it also lies less than max(contact_half_width, r - (half_width - contact_half_width)) to the
// side: passing a wall the UAV already grazes does not block, flying into it does. A contact width
// <= 0 or >= half_width gives one rule for all hits (the rule before contact_half_width existed). `ranges` holds num_rays rays, ray i at 2 pi i / num_rays (S4); a ray without hit
// reads the LiDAR range, so the result is at most that range. A ray reading at least `no_return`
// (the LiDAR range, when given) is a ray without a return: it adds no_return itself instead of
// r cos(delta), so a free corridor reads exactly the range.
double DirectionalClearance(const float* ranges, int num_rays, double angle, double half_width,
                            double contact_half_width,
                            double no_return = std::numeric_limits<double>::infinity());
// The same with the corridor widths of an intervention config.
double DirectionalClearance(const float* ranges, int num_rays, double angle, const InterventionConfig& config);

// Passage readings (ours; ObsConfig::passage_half_width): for each 45-degree LiDAR sector k of
// S4 ([k, k + 1) * 45 degrees), the longest free length of a body corridor of half width
// `half_width` over kPassageDirections directions spread evenly inside the sector, divided by
// lidar_range (so in [0, 1], 1 = free to the range). A ray reading lidar_range or more is no
// return. Where the nearest-return sector of S4 reads a door's frame, this reads the way through
// it. `out` holds kNumSectors values; `points` is scratch (the returns as points).
inline constexpr int kPassageDirections = 15;  // 3 degrees apart
void PassageSectors(const float* ranges, int num_rays, double lidar_range, double half_width, float* out,
                    std::vector<Eigen::Vector2d>* points);

// Whether the goal (horizontal offset `to_goal`) is in line of sight for the release and the
// hold: the body corridor towards it is free up to min(|to_goal|, lidar_range), by
// DirectionalClearance with the config's widths (and, with sight_beyond_range, rays without a
// return free to the full range).
bool GoalInSight(const float* ranges, int num_rays, double lidar_range, const Eigen::Vector2d& to_goal,
                 const InterventionConfig& config);

// The openings of a scan (InterventionConfig::openings): for each maximal run of rays reading
// `depth` or more, bounded on both sides by returns nearer than depth, the direction (in [0, 2 pi))
// of the middle of the chord between those two returns, when the chord is at least min_width
// long. No ray nearer than depth = open all round = no openings. Fills `angles` (cleared first;
// its capacity is reused, so a caller that keeps it does not allocate per step).
void OpeningDirections(const float* ranges, int num_rays, double depth, double min_width, std::vector<double>* angles);

// Scores the candidates of eq. (escape_score) and picks the best. `recent_motion` is the mean
// horizontal motion (backtracking = moving against it).
// `goal_direction` (horizontal, any length; zero = unknown) feeds the goal_regress term.
void ChooseEscapeDirection(const Eigen::Vector2d& position, const VisitMemory& memory, const float* ranges,
                           int num_rays, double lidar_range, const Eigen::Vector2d& recent_motion,
                           const InterventionConfig& config, EscapeChoice* choice,
                           const Eigen::Vector2d& goal_direction = Eigen::Vector2d::Zero());

// The override action: fly `angle` at config.speed of full speed, hold altitude `hold_z`.
Eigen::Vector3d OverrideAction(double angle, double z, double hold_z, const InterventionConfig& config);

// Per-agent monitor: window of distances and goal readings, timer and cooldown.
class LocalOptimaMonitor {
 public:
  LocalOptimaMonitor(const InterventionConfig& config, int window);
  const InterventionConfig& config() const { return config_; }

  void Reset();
  // Call after each step with the agent's state and its (already updated) visit memory.
  // Returns true when the diagnosis triggers at this step (penalty due; the override starts
  // at the next step if the intervention is enabled). `flags()` gives the raw conditions.
  // `hold` = keep a running override from expiring at this step (the task-aware hold; the
  // caller decides, the monitor only enforces max_override).
  bool Update(double distance, double goal_reading, const VisitMemory& memory, double r_goal, bool hold = false);

  // True while the next action is to be overridden.
  bool active() const { return config_.enabled && timer_ > 0; }
  int timer() const { return timer_; }
  int cooldown() const { return cooldown_; }
  const LocalOptimaFlags& flags() const { return flags_; }
  const WindowSummary& summary() const { return summary_; }
  double escape_angle() const { return escape_angle_; }
  void set_escape_angle(double angle) { escape_angle_ = angle; }
  // Ends the current override early (its cooldown starts).
  void Release() {
    if (timer_ > 0) {
      timer_ = 0;
      cooldown_ = config_.cooldown;
    }
  }
  int level() const { return level_; }
  int overridden_steps() const { return elapsed_; }
  // Called when an agent arrived: no further trigger or override.
  void Stop() { timer_ = 0; cooldown_ = 0; stopped_ = true; }

 private:
  InterventionConfig config_;
  int window_;
  std::vector<double> distances_;  // (<= W) oldest first
  std::vector<double> readings_;   // (<= W) oldest first
  LocalOptimaFlags flags_;
  WindowSummary summary_;
  int timer_ = 0, cooldown_ = 0;
  double escape_angle_ = 0.0;
  bool stopped_ = false;
  int level_ = 0;                   // escalation level of the current/last override
  int elapsed_ = 0;                 // steps into the current override
  double best_at_trigger_ = 0.0;    // best goal distance at the last trigger
  double best_distance_ = 0.0;      // best goal distance so far
};

// The intervention of one team (S8): each agent's monitor, its escape candidates and its sensed
// map (plan_cell > 0, task/sensed_map.hpp), with the rules NavEnv's step applies at two points.
// Before the simulator, Override gives a running override's action in place of the policy's;
// after it, Diagnose runs the diagnosis, chooses the escape on a trigger, and decides the approach
// and the release. The caller owns the world state and the visitation memories and passes them
// in, as NavEnv does:
//
//   TeamIntervention team(task.intervention, task.obs.memory.window, sim);
//   team.Resize(n, bounds_min, bounds_max);  // a new scenario
//   team.Reset(state);                        // each episode's start
//   // each step: for each agent, Override(i, state, memory[i], &action) replaces its command when
//   // true; the simulator steps; team.IntegrateScans(state); then for each agent, with `moved` its
//   // horizontal displacement, memory[i].Visit(position) and Diagnose(i, state, memory[i], moved).
class TeamIntervention {
 public:
  // `window` is the diagnosis window W (MemoryConfig::window); `sim` gives the LiDAR, the UAV's
  // radius, its take-off altitude (the override's) and r_goal.
  TeamIntervention(const InterventionConfig& config, int window, const SimConfig& sim);
  ~TeamIntervention();
  TeamIntervention(TeamIntervention&&) noexcept;
  TeamIntervention& operator=(TeamIntervention&&) noexcept;

  // Sizes every per-agent buffer for `num_agents` agents over the horizontal bounds (a new
  // scenario).
  void Resize(int num_agents, const Eigen::Vector2d& bounds_min, const Eigen::Vector2d& bounds_max);
  // An episode's start: every monitor, motion and approach reset (stopped for an agent that
  // starts arrived), each escape choice emptied, each map cleared and given the first scan, the
  // override count zeroed.
  void Reset(const WorldState& state);
  // Agent i before the simulator step: true when its override runs (it has not arrived and its
  // monitor is active), with the override's action in `action`: the goal's bearing while it
  // approaches a visible goal, else its planned path, else the scored escape, re-scored when
  // the way flown has closed (replan_clearance) or at every step with switch_margin's hysteresis.
  bool Override(int i, const WorldState& state, const VisitMemory& memory, Eigen::Vector3d* action);
  // After the simulator step: the scan of every agent still flying into its map (plan_cell > 0).
  void IntegrateScans(const WorldState& state);
  // Agent i after the step, `memory` already holding its new position and `moved` (m) its
  // horizontal displacement over the step: the recent-motion average, then the diagnosis (the
  // monitor stops for an arrived agent), the escape chosen on a trigger (planned, else scored),
  // the approach and the task-aware release. True if the diagnosis triggered at this step.
  bool Diagnose(int i, const WorldState& state, const VisitMemory& memory, const Eigen::Vector2d& moved);

  const LocalOptimaMonitor& monitor(int i) const { return monitors_[i]; }
  // The escape candidates last scored for agent i (kept while its override runs).
  const EscapeChoice& escape(int i) const { return escapes_[i]; }
  // Agent i's map of its returns; nullptr with plan_cell = 0.
  const SensedMap* sensed_map(int i) const;
  // Whether the escape last chosen for agent i in this step (by Override or Diagnose) was in
  // dead-end mode; cleared by Override.
  bool dead_end(int i) const { return dead_end_[i] != 0; }
  // Agent-steps with the override since the last Reset.
  int override_steps() const { return override_steps_; }

 private:
  void IntegrateScan(int i, const WorldState& state);
  // The planned escape's bearing into the monitor; false when the map shows no path to the goal.
  bool PlanEscape(int i, const WorldState& state, bool replan);
  void ChooseEscape(int i, const WorldState& state, const VisitMemory& memory);

  InterventionConfig config_;
  int window_;
  SimConfig sim_;
  std::vector<LocalOptimaMonitor> monitors_;  // (N)
  std::vector<EscapeChoice> escapes_;         // (N) scored on a trigger and re-scored
  std::vector<SensedMap> maps_;               // (N) with plan_cell > 0, else empty
  std::vector<Eigen::Vector2d> teammates_;    // IntegrateScan's buffer: the other agents' positions
  std::vector<Eigen::Vector2d> motion_;       // (N) decayed mean displacement per step, m
  std::vector<char> approaching_;             // (N) the override flies the goal's bearing (approach_clearance)
  std::vector<char> dead_end_;                // (N) see dead_end()
  int override_steps_ = 0;
};

}  // namespace coopnav
