// The task config's field lists (core/json_archive.hpp): observation, reward, intervention and
// safety sections, for every loader that embeds them (e.g. a training config's "reward": {...}).
#pragma once

#include <string>

#include "coopnav/task/config.hpp"
#include "core/json_archive.hpp"
#include "intervention/config_json.hpp"

namespace coopnav::detail {

template <typename Archive>
void Serialize(Archive* a, MemoryConfig* c) {
  a->Visit("cell", &c->cell, 0.01, 100, "m, edge of a visit-grid cell (S6)");
  a->Visit("window", &c->window, 2, 100000, "W, steps of the sliding window (S6, S8)");
  a->Visit("span_scale", &c->span_scale, 0.01, 1000, "m, the span feature is span / span_scale, clipped to 1");
  a->Visit("rho_target", &c->rho_target, 0, 1, "rho_0, target unique-cell ratio (S7, S8)");
}

template <typename Archive>
void Serialize(Archive* a, GuideObsConfig* c) {
  a->Visit("cell", &c->cell, 0.05, 10.0, "m, edge of a sensed-map cell");
  a->Visit("lookahead", &c->lookahead, 0.1, 100.0, "m, the look-ahead point's distance along the path");
  a->Visit("every", &c->every, 1, 1000, "steps between replans");
}

template <typename Archive>
void Serialize(Archive* a, ScanObsConfig* c) {
  a->Visit("sectors", &c->sectors, 1, 4096, "sectors of the fine scan (<= the LiDAR's rays)");
}

template <typename Archive>
void Serialize(Archive* a, TeammatesObsConfig* c) {
  a->Visit("count", &c->count, 1, 64, "nearest teammates in the block");
}

template <typename Archive>
void Serialize(Archive* a, ObsConfig* c) {
  a->Visit("theta", &c->theta, 0.0, 1.0, "normalised occlusion threshold of omega and kappa");
  a->Visit("history", &c->history, 1, 1024, "K, observations in the actor's window (S6)");
  a->Visit("goal_z_by_height", &c->goal_z_by_height, "index 2 divided by the flight volume's height, not d_max");
  a->Visit("lidar_log_r0", &c->lidar_log_r0, 0.0, 1000.0, "m, log scale of the sector readings; 0 = d / R (S6)");
  a->Visit("passage_half_width", &c->passage_half_width, 0.0, 100.0, "m, sectors as passage readings; 0 = off");
  a->VisitSection("memory", &c->memory, "the visitation memory");
  a->VisitOptional("guide", &c->guide, "the sensed-map path's look-ahead block; absent = off");
  a->VisitOptional("scan", &c->scan, "the fine-sector scan block; absent = off");
  a->VisitOptional("teammates", &c->teammates, "the nearest teammates' block; absent = off");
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
  a->VisitSection("intervention", &c->intervention, "the local-optima diagnosis and override (S8; docs/intervention.md)");
  a->VisitSection("safety", &c->safety, "the safety filter");
}

}  // namespace coopnav::detail
