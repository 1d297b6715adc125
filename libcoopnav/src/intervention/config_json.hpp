// The intervention config's field lists (core/json_archive.hpp): one per part, nested as the
// structs are, read by every loader that embeds an "intervention" section. A section written in
// the flat form of earlier releases is read through MigrateFlatIntervention (config_migration.hpp).
#pragma once

#include <string>

#include "coopnav/intervention/config.hpp"
#include "core/json_archive.hpp"
#include "intervention/config_migration.hpp"

namespace coopnav::detail {

template <typename Archive>
void Serialize(Archive* a, BodyCorridor* c) {
  a->Visit("half_width", &c->half_width, 0, 100, "m, the corridor a direction's clearance is measured in");
  a->Visit("contact_half_width", &c->contact_half_width, 0, 100, "m, corridor for hits beside the UAV; 0 = half_width");
}

template <typename Archive>
void Serialize(Archive* a, DiagnosisConfig* c) {
  a->Visit("hover_span", &c->hover_span, 0, 100, "m, C_hover: span below this");
  a->Visit("block_distance", &c->block_distance, 0, 1000, "m, C_block: goal closer than this");
  a->Visit("min_progress", &c->min_progress, -10, 10, "m/step, C_block, C_wander, C_stall: mean progress below this");
  a->Visit("block_reading", &c->block_reading, 0, 1, "C_block: mean normalised reading towards the goal below this");
  a->Visit("wander_distance", &c->wander_distance, 0, 1000, "m, C_wander: goal farther than this");
  a->Visit("wander_span", &c->wander_span, 0, 1000, "m, C_wander: span above this");
  a->Visit("stall", &c->stall, "C_stall (ours): low progress at any distance and span");
  a->Visit("goal_margin", &c->goal_margin, 0, 100, "m, trigger only when d > r_goal + goal_margin");
}

template <typename Archive>
void Serialize(Archive* a, ApproachConfig* c) {
  a->Visit("clearance", &c->clearance, 0, 1000, "m, the goal sector's reading a release needs");
}

template <typename Archive>
void Serialize(Archive* a, ScheduleConfig* c) {
  a->Visit("duration", &c->duration, 1, 10000, "steps an override lasts, per level");
  a->Visit("cooldown", &c->cooldown, 0, 10000, "steps after an override before the next trigger");
  a->Visit("max_level", &c->max_level, 1, 1000, "levels of the graded duration");
  a->Visit("escalation_progress", &c->escalation_progress, 0, 1000, "m, goal progress that resets the level");
  a->Visit("release_on_goal_visible", &c->release_on_goal_visible, "end the override once the goal is in sight");
  a->Visit("min_override", &c->min_override, 0, 10000, "steps before a release");
  a->Visit("hold_until_goal_visible", &c->hold_until_goal_visible, "hold the override while the goal is hidden");
  a->Visit("max_override", &c->max_override, 1, 100000, "steps, longest override with the hold");
  a->Visit("graded_release", &c->graded_release, "a release waits for the level's graded duration");
  a->Visit("sight_beyond_range", &c->sight_beyond_range, "a ray without a return is free to the full range");
  a->VisitOptional("approach", &c->approach, "release only once the goal's sector reads clear; absent = off");
}

template <typename Archive>
void Serialize(Archive* a, NoveltyProbes* c) {
  a->Visit("near", &c->near, 0, 100, "m, first novelty probe along a direction");
  a->Visit("far", &c->far, 0, 100, "m, last novelty probe");
  a->Visit("step", &c->step, 0.01, 100, "m, spacing of the probes");
  a->Visit("radius", &c->radius, 0, 100, "m, disk a probe reads; 0 = the centre cell only");
  a->Rule([c](const JsonView& view) {
    if (c->far < c->near) view["far"].Fail("expected far >= near, got " + std::to_string(c->far));
  });
}

template <typename Archive>
void Serialize(Archive* a, EscapeWeights* c) {
  a->Visit("novelty", &c->novelty, 0, kBigCoefficient, "w_nu of eq. (escape_score)");
  a->Visit("clearance", &c->clearance, 0, kBigCoefficient, "w_cl of eq. (escape_score)");
  a->Visit("penalty", &c->penalty, 0, kBigCoefficient, "w_r of eq. (escape_score)");
}

template <typename Archive>
void Serialize(Archive* a, DeadEndMode* c) {
  a->Visit("clearance", &c->clearance, 0, 100, "m, a candidate with less clearance is blocked");
  a->Visit("count", &c->count, 0, 360, "blocked candidates that make a dead end");
  a->VisitSection("weights", &c->weights, "the clearance-dominant weights of the dead-end mode");
}

template <typename Archive>
void Serialize(Archive* a, OpeningsConfig* c) {
  a->Visit("depth", &c->depth, 0.01, 1000, "m, depth of an opening");
  a->Visit("half_width", &c->half_width, 0, 100, "m, body corridor of openings; 0 = the corridor's");
}

template <typename Archive>
void Serialize(Archive* a, EscapeScoreConfig* c) {
  a->Visit("num_candidates", &c->num_candidates, 1, 360, "uniform horizontal escape directions");
  a->VisitSection("probes", &c->probes, "the novelty probes along a direction");
  a->VisitSection("weights", &c->weights, "the weights of eq. (escape_score)");
  a->VisitSection("dead_end", &c->dead_end, "the dead-end mode");
  a->Visit("clearance_horizon", &c->clearance_horizon, 0.01, 1000, "m, clearance beyond this counts as clear");
  a->Visit("goal_regress", &c->goal_regress, 0, kBigCoefficient, "weight of moving away from the goal in pen");
  a->VisitOptional("openings", &c->openings, "one candidate per opening of the scan; absent = off");
  a->Rule([c](const JsonView& view) {
    if (c->dead_end.count > c->num_candidates)
      view["dead_end"]["count"].Fail("expected count <= num_candidates (" + std::to_string(c->num_candidates) +
                                     "), got " + std::to_string(c->dead_end.count));
  });
}

template <typename Archive>
void Serialize(Archive* a, ScoredEscapeConfig* c) {
  a->VisitSection("score", &c->score, "eq. (escape_score): candidates, probes, weights, dead end, openings");
  a->Visit("replan_clearance", &c->replan_clearance, 0, 100, "m, re-choose when the chosen way closes");
  a->Visit("rescore_each_step", &c->rescore_each_step, "re-score the candidates at every overridden step");
  a->Visit("switch_margin", &c->switch_margin, 0, kBigCoefficient, "score margin to switch direction (hysteresis)");
  a->Visit("motion_decay", &c->motion_decay, 0, 1, "decay of the recent mean motion");
}

template <typename Archive>
void Serialize(Archive* a, PlannerConfig* c) {
  a->Visit("cell", &c->cell, 0.05, 100, "m, edge of a sensed-map cell");
  a->Visit("clearance", &c->clearance, 0, 100, "m, nearer a return a cell costs 20 m extra");
  a->Visit("margin", &c->margin, 0, 100, "m, nearer a return a cell costs up to twice its length");
  a->Visit("lookahead", &c->lookahead, 0, 100, "m, how far along the path the override aims");
  a->Visit("every", &c->every, 1, 100000, "steps between replans");
  a->Visit("skip_teammates", &c->skip_teammates, "returns near teammates stay off the sensed map");
  a->Rule([c](const JsonView& view) {
    // The cost field brushes a disc of margin around every occupied cell at each plan.
    if (c->margin > 64.0 * c->cell)
      view["margin"].Fail("expected at most 64 cell (" + std::to_string(64.0 * c->cell) + " m), got " +
                          std::to_string(c->margin));
    if (c->margin < c->clearance)
      view["margin"].Fail("expected margin >= clearance (" + std::to_string(c->clearance) + " m), got " +
                          std::to_string(c->margin));
  });
}

template <typename Archive>
void Serialize(Archive* a, OverrideActionConfig* c) {
  a->Visit("speed", &c->speed, 0, 1, "override speed, fraction of full horizontal speed");
  a->Visit("altitude_gain", &c->altitude_gain, 0, 100, "vertical action per metre of altitude error");
}

template <typename Archive>
void SerializeFields(Archive* a, InterventionConfig* c) {
  a->VisitPreset("preset", c, InterventionPresets(), "a named preset the other keys are read over");
  a->Visit("enabled", &c->enabled, "the override of S8; off = diagnose and penalise only");
  a->VisitSection("corridor", &c->corridor, "the body corridor of clearances and line of sight");
  a->VisitSection("diagnosis", &c->diagnosis, "the conditions of eq. (local_opt)");
  a->VisitSection("schedule", &c->schedule, "trigger, duration, cooldown, levels, hold, release, approach");
  a->VisitSection("escape", &c->escape, "the scored escape of eq. (escape_score)");
  a->VisitOptional("planner", &c->planner, "the planned escape on the sensed map; absent = off");
  a->VisitSection("action", &c->action, "the override's action");
}

template <typename Archive>
void Serialize(Archive* a, InterventionConfig* c) {
  SerializeFields(a, c);
}

// The reader first turns a flat section of earlier releases into the nested form (errors then
// name the nested keys, the source saying the section was migrated).
inline void Serialize(JsonReadArchive* a, InterventionConfig* c) {
  const JsonView& view = a->view();
  if (!IsFlatIntervention(view.json())) {
    SerializeFields(a, c);
    return;
  }
  CheckFlatSwitches(view);
  const Json nested = MigrateFlatIntervention(view.json());
  for (const auto& item : view.json().items()) a->Has(item.key().c_str());  // all read below
  JsonReadArchive::Read(JsonView(nested, view.source() + " (flat intervention keys, migrated)", view.pointer()), c);
}

}  // namespace coopnav::detail
