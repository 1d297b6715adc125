// The task config's field lists (core/json_archive.hpp): observation, reward, intervention and
// safety sections, for every loader that embeds them (e.g. a training config's "reward": {...}).
#pragma once

#include <string>

#include "coopnav/task/config.hpp"
#include "core/json_archive.hpp"

namespace coopnav::detail {

inline constexpr double kBigCoefficient = 1e6;  // generous upper bound for coefficients: catches typos like 1e30

template <typename Archive>
void Serialize(Archive* a, MemoryConfig* c) {
  a->Visit("cell", &c->cell, 0.01, 100, "m, edge of a visit-grid cell (S6)");
  a->Visit("window", &c->window, 2, 100000, "W, steps of the sliding window (S6, S8)");
  a->Visit("span_scale", &c->span_scale, 0.01, 1000, "m, the span feature is span / span_scale, clipped to 1");
  a->Visit("rho_target", &c->rho_target, 0, 1, "rho_0, target unique-cell ratio (S7, S8)");
}

template <typename Archive>
void Serialize(Archive* a, ObsConfig* c) {
  a->Visit("theta", &c->theta, 0.0, 1.0, "normalised occlusion threshold of omega and kappa");
  a->Visit("history", &c->history, 1, 1024, "K, observations in the actor's window (S6)");
  a->Visit("goal_z_by_height", &c->goal_z_by_height, "index 2 divided by the flight volume's height, not d_max");
  a->Visit("lidar_log_r0", &c->lidar_log_r0, 0.0, 1000.0, "m, log scale of the sector readings; 0 = d / R (S6)");
  a->Visit("passage_half_width", &c->passage_half_width, 0.0, 100.0, "m, sectors as passage readings; 0 = off");
  a->VisitSection("memory", &c->memory, "the visitation memory");
}

template <typename Archive>
void Serialize(Archive* a, RewardConfig* c) {
  constexpr double kBig = kBigCoefficient;
  a->Visit("w_d", &c->w_d, 0, kBig, "per metre of improvement over the best distance so far");
  a->Visit("w_p", &c->w_p, 0, kBig, "per metre of goal distance, every step");
  a->Visit("beta", &c->beta, 0, 1, "share of the distance penalty given back in a corridor");
  a->Visit("w_c", &c->w_c, 0, kBig, "weak forward signal inside a corridor");
  a->Visit("w_n", &c->w_n, 0, kBig, "novelty w_n / sqrt(n + 1)");
  a->Visit("w_l", &c->w_l, 0, kBig, "loop penalty w_l max(0, rho_0 - rho)");
  a->Visit("w_s1", &c->w_s1, 0, kBig, "per metre inside tau_1");
  a->Visit("tau_1", &c->tau_1, 0, 100, "m, outer proximity band");
  a->Visit("w_s2", &c->w_s2, 0, kBig, "per metre inside tau_2");
  a->Visit("tau_2", &c->tau_2, 0, 100, "m, inner proximity band (<= tau_1)");
  a->Visit("w_align", &c->w_align, 0, kBig, "alignment with the goal direction");
  a->Visit("w_prog", &c->w_prog, 0, kBig, "aligned progress");
  a->Visit("w_opt", &c->w_opt, 0, kBig, "local-optimum penalty");
  a->Visit("p_static", &c->p_static, 0, kBig, "collision with a static obstacle");
  a->Visit("p_agent", &c->p_agent, 0, kBig, "collision with another UAV");
  a->Visit("p_dynamic", &c->p_dynamic, 0, kBig, "collision with a moving obstacle");
  a->Visit("r_progressive", &c->r_progressive, 0, kBig, "progress 1 - d/d_0 reaches progressive_fraction");
  a->Visit("progressive_fraction", &c->progressive_fraction, 0, 1, "share of the start distance for r_progressive");
  a->Visit("r_near", &c->r_near, 0, kBig, "d < r_near of the UAV config");
  a->Visit("r_arrive", &c->r_arrive, 0, kBig, "d < r_goal");
  a->Visit("c_1", &c->c_1, 0, kBig, "team synchrony");
  a->Visit("c_2", &c->c_2, 0, kBig, "team spread");
  a->Visit("c_3", &c->c_3, 0, kBig, "arrival gap, once");
  a->Visit("b_all_arrived", &c->b_all_arrived, 0, kBig, "every UAV arrived, once");
  a->Visit("b_all_near", &c->b_all_near, 0, kBig, "every UAV near, once");
  a->Visit("b_all_progressive", &c->b_all_progressive, 0, kBig, "every UAV progressive, once");
  a->Visit("b_team_collision", &c->b_team_collision, 0, kBig, "subtracted on any collision in the step");
  a->Visit("w_safe", &c->w_safe, 0, kBig, "safety-filter correction penalty");
  a->Visit("vertical_proximity", &c->vertical_proximity, "the proximity terms see floor and ceiling");
  a->Rule([c](const JsonView& view) {
    if (c->tau_2 > c->tau_1) view["tau_2"].Fail("expected tau_2 <= tau_1, got " + std::to_string(c->tau_2));
  });
}

template <typename Archive>
void Serialize(Archive* a, InterventionConfig* c) {
  constexpr double kBig = kBigCoefficient;
  a->Visit("enabled", &c->enabled, "the override of S8; off = diagnose and penalise only");
  a->Visit("hover_span", &c->hover_span, 0, 100, "m, C_hover: span below this");
  a->Visit("block_distance", &c->block_distance, 0, 1000, "m, C_block: goal closer than this");
  a->Visit("min_progress", &c->min_progress, -10, 10, "m/step, C_block and C_wander: mean progress below this");
  a->Visit("block_reading", &c->block_reading, 0, 1, "C_block: mean normalised reading towards the goal below this");
  a->Visit("wander_distance", &c->wander_distance, 0, 1000, "m, C_wander: goal farther than this");
  a->Visit("wander_span", &c->wander_span, 0, 1000, "m, C_wander: span above this");
  a->Visit("goal_margin", &c->goal_margin, 0, 100, "m, trigger only when d > r_goal + goal_margin");
  a->Visit("duration", &c->duration, 1, 10000, "steps the override lasts");
  a->Visit("cooldown", &c->cooldown, 0, 10000, "steps after an override before the next trigger");
  a->Visit("num_candidates", &c->num_candidates, 1, 360, "horizontal escape directions");
  a->Visit("probe_near", &c->probe_near, 0, 100, "m, first novelty probe along a direction");
  a->Visit("probe_far", &c->probe_far, 0, 100, "m, last novelty probe");
  a->Visit("probe_step", &c->probe_step, 0.01, 100, "m, spacing of the probes");
  a->Visit("probe_radius", &c->probe_radius, 0, 100, "m, disk a probe reads; 0 = the centre cell only");
  a->Visit("half_width", &c->half_width, 0, 100, "m, corridor a direction's clearance is measured in");
  a->Visit("contact_half_width", &c->contact_half_width, 0, 100, "m, corridor for hits near the UAV; 0 = off");
  a->Visit("w_novelty", &c->w_novelty, 0, kBig, "w_nu of the escape score");
  a->Visit("w_clearance", &c->w_clearance, 0, kBig, "w_cl of the escape score");
  a->Visit("w_penalty", &c->w_penalty, 0, kBig, "w_r of the escape score");
  a->Visit("dead_end_clearance", &c->dead_end_clearance, 0, 100, "m, a candidate with less clearance is blocked");
  a->Visit("dead_end_count", &c->dead_end_count, 0, 360, "blocked candidates that make a dead end");
  a->Visit("dead_w_novelty", &c->dead_w_novelty, 0, kBig, "w_nu of the dead-end mode");
  a->Visit("dead_w_clearance", &c->dead_w_clearance, 0, kBig, "w_cl of the dead-end mode");
  a->Visit("dead_w_penalty", &c->dead_w_penalty, 0, kBig, "w_r of the dead-end mode");
  a->Visit("replan_clearance", &c->replan_clearance, 0, 100, "m, re-score when the chosen way closes");
  a->Visit("clearance_horizon", &c->clearance_horizon, 0.01, 1000, "m, clearance beyond this counts as clear");
  a->Visit("max_level", &c->max_level, 1, 1000, "levels of the graded duration");
  a->Visit("escalation_progress", &c->escalation_progress, 0, 1000, "m, goal progress that resets the level");
  a->Visit("release_on_goal_visible", &c->release_on_goal_visible, "end the override once the goal is in sight");
  a->Visit("min_override", &c->min_override, 0, 10000, "steps before a release");
  a->Visit("hold_until_goal_visible", &c->hold_until_goal_visible, "hold the override while the goal is hidden");
  a->Visit("max_override", &c->max_override, 1, 100000, "steps, longest override with the hold");
  a->Visit("rescore_each_step", &c->rescore_each_step, "re-score the candidates at every overridden step");
  a->Visit("switch_margin", &c->switch_margin, 0, kBig, "score margin to switch direction (hysteresis)");
  a->Visit("speed", &c->speed, 0, 1, "override speed, fraction of full horizontal speed");
  a->Visit("altitude_gain", &c->altitude_gain, 0, 100, "vertical action per metre of altitude error");
  a->Visit("motion_decay", &c->motion_decay, 0, 1, "decay of the recent mean motion");
  a->Visit("goal_regress", &c->goal_regress, 0, kBig, "weight of moving away from the goal in pen");
  a->Visit("stall", &c->stall, "C_stall (ours): low progress at any distance and span");
  a->Visit("sight_beyond_range", &c->sight_beyond_range, "a ray without a return is free to the full range");
  a->Visit("openings", &c->openings, "score one candidate per opening of the scan");
  a->Visit("opening_depth", &c->opening_depth, 0.01, 1000, "m, depth of an opening");
  a->Visit("opening_half_width", &c->opening_half_width, 0, 100, "m, body corridor of openings; 0 = half_width");
  a->Visit("approach_clearance", &c->approach_clearance, 0, 1000, "m, sector reading a release needs; 0 = off");
  a->Visit("plan_cell", &c->plan_cell, 0, 100, "m, edge of a sensed-map cell; 0 = no planned escape");
  a->Visit("plan_clearance", &c->plan_clearance, 0, 100, "m, nearer a return a cell costs 20 m extra");
  a->Visit("plan_margin", &c->plan_margin, 0, 100, "m, nearer a return a cell costs up to twice its length");
  a->Visit("plan_lookahead", &c->plan_lookahead, 0, 100, "m, how far along the path the override aims");
  a->Visit("plan_every", &c->plan_every, 1, 100000, "steps between replans");
  a->Visit("plan_skip_teammates", &c->plan_skip_teammates, "returns near teammates stay off the sensed map");
  a->Visit("graded_release", &c->graded_release, "a release waits for the level's graded duration");
  a->Rule([c](const JsonView& view) {
    if (c->probe_far < c->probe_near)
      view["probe_far"].Fail("expected probe_far >= probe_near, got " + std::to_string(c->probe_far));
    if (c->dead_end_count > c->num_candidates)
      view["dead_end_count"].Fail("expected dead_end_count <= num_candidates, got " + std::to_string(c->dead_end_count));
    if (c->plan_cell > 0.0 && c->plan_cell < 0.05)
      view["plan_cell"].Fail("expected 0 (off) or at least 0.05 m, got " + std::to_string(c->plan_cell));
    if (c->plan_cell > 0.0) {
      // The cost field brushes a disc of plan_margin around every occupied cell at each plan.
      if (c->plan_margin > 64.0 * c->plan_cell)
        view["plan_margin"].Fail("expected at most 64 plan_cell (" + std::to_string(64.0 * c->plan_cell) + " m), got " +
                                 std::to_string(c->plan_margin));
      if (c->plan_margin < c->plan_clearance)
        view["plan_margin"].Fail("expected plan_margin >= plan_clearance (" + std::to_string(c->plan_clearance) +
                                 " m), got " + std::to_string(c->plan_margin));
    }
  });
}

template <typename Archive>
void Serialize(Archive* a, SafetyConfig* c) {
  a->Visit("enabled", &c->enabled, "the safety filter; off = the paper's system");
  a->Visit("gamma", &c->gamma, 1e-6, 1, "CBF rate: the share of the clearance a step may use");
  a->Visit("margin", &c->margin, 0, 10, "m beyond the UAV radius");
  a->Visit("neighbourhood", &c->neighbourhood, 1, 1000, "rays, a constraint is the nearest return within this");
  a->Visit("jump", &c->jump, 0, 100, "m, a range jump that starts a new stretch of rays");
  a->Visit("agents", &c->agents, "pairwise barriers with the other UAVs");
  a->Visit("vertical", &c->vertical, "floor and ceiling constraints");
  a->Visit("max_obstacle_speed", &c->max_obstacle_speed, 0, 100, "m/s, cap of an estimated approach speed");
  a->Visit("min_obstacle_speed", &c->min_obstacle_speed, 0, 100, "m/s, slower estimated approach is static");
  a->VisitEnum("moving", &c->moving,
               EnumNames<MovingEstimate>{{"off", MovingEstimate::kOff}, {"scan", MovingEstimate::kScan},
                                         {"truth", MovingEstimate::kTruth}},
               "how moving obstacles' speeds are estimated");
  a->VisitEnum("replay_action", &c->replay_action,
               EnumNames<ReplayAction>{{"proposed", ReplayAction::kProposed}, {"executed", ReplayAction::kExecuted}},
               "the action the buffers store");
}

template <typename Archive>
void Serialize(Archive* a, TaskConfig* c) {
  a->VisitSection("obs", &c->obs, "the observation");
  a->VisitSection("reward", &c->reward, "the rewards (S7)");
  a->VisitSection("intervention", &c->intervention, "the local-optima monitor and escape (S8)");
  a->VisitSection("safety", &c->safety, "the safety filter");
}

}  // namespace coopnav::detail
