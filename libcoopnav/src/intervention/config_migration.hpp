// The flat "intervention" section of earlier releases (52 keys side by side, parts switched off
// by sentinels) and its one migration to the nested form of intervention/config.hpp
// (docs/intervention.md, "Configuration: the flat form"). Old run directories, checkpoints and
// user configs keep loading through it; `coopnav-inspect migrate-config` rewrites a file with it.
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/json.hpp"

namespace coopnav::detail {

// A flat key and where it lives now (a JSON pointer below "intervention").
struct FlatInterventionKey {
  const char* flat;
  const char* pointer;
};

// Every flat key but "enabled" (which kept its place). The switches (plan_cell, openings,
// approach_clearance) are handled by MigrateFlatIntervention itself.
inline const std::vector<FlatInterventionKey>& FlatInterventionKeys() {
  static const std::vector<FlatInterventionKey> keys = {
      {"hover_span", "/diagnosis/hover_span"},
      {"block_distance", "/diagnosis/block_distance"},
      {"min_progress", "/diagnosis/min_progress"},
      {"block_reading", "/diagnosis/block_reading"},
      {"wander_distance", "/diagnosis/wander_distance"},
      {"wander_span", "/diagnosis/wander_span"},
      {"stall", "/diagnosis/stall"},
      {"goal_margin", "/diagnosis/goal_margin"},
      {"duration", "/schedule/duration"},
      {"cooldown", "/schedule/cooldown"},
      {"max_level", "/schedule/max_level"},
      {"escalation_progress", "/schedule/escalation_progress"},
      {"release_on_goal_visible", "/schedule/release_on_goal_visible"},
      {"min_override", "/schedule/min_override"},
      {"hold_until_goal_visible", "/schedule/hold_until_goal_visible"},
      {"max_override", "/schedule/max_override"},
      {"graded_release", "/schedule/graded_release"},
      {"sight_beyond_range", "/schedule/sight_beyond_range"},
      {"approach_clearance", "/schedule/approach/clearance"},
      {"half_width", "/corridor/half_width"},
      {"contact_half_width", "/corridor/contact_half_width"},
      {"num_candidates", "/escape/score/num_candidates"},
      {"probe_near", "/escape/score/probes/near"},
      {"probe_far", "/escape/score/probes/far"},
      {"probe_step", "/escape/score/probes/step"},
      {"probe_radius", "/escape/score/probes/radius"},
      {"w_novelty", "/escape/score/weights/novelty"},
      {"w_clearance", "/escape/score/weights/clearance"},
      {"w_penalty", "/escape/score/weights/penalty"},
      {"dead_end_clearance", "/escape/score/dead_end/clearance"},
      {"dead_end_count", "/escape/score/dead_end/count"},
      {"dead_w_novelty", "/escape/score/dead_end/weights/novelty"},
      {"dead_w_clearance", "/escape/score/dead_end/weights/clearance"},
      {"dead_w_penalty", "/escape/score/dead_end/weights/penalty"},
      {"clearance_horizon", "/escape/score/clearance_horizon"},
      {"goal_regress", "/escape/score/goal_regress"},
      {"openings", "/escape/score/openings"},
      {"opening_depth", "/escape/score/openings/depth"},
      {"opening_half_width", "/escape/score/openings/half_width"},
      {"replan_clearance", "/escape/replan_clearance"},
      {"rescore_each_step", "/escape/rescore_each_step"},
      {"switch_margin", "/escape/switch_margin"},
      {"motion_decay", "/escape/motion_decay"},
      {"plan_cell", "/planner/cell"},
      {"plan_clearance", "/planner/clearance"},
      {"plan_margin", "/planner/margin"},
      {"plan_lookahead", "/planner/lookahead"},
      {"plan_every", "/planner/every"},
      {"plan_skip_teammates", "/planner/skip_teammates"},
      {"speed", "/action/speed"},
      {"altitude_gain", "/action/altitude_gain"},
  };
  return keys;
}

// True if `section` (the object under "intervention") holds any flat key.
template <typename J>
bool IsFlatIntervention(const J& section) {
  if (!section.is_object()) return false;
  for (const auto& k : FlatInterventionKeys())
    if (section.contains(k.flat)) return true;
  return false;
}

// The switches of the flat form must have the types its reader required (throws naming the
// file and the key's pointer).
inline void CheckFlatSwitches(const JsonView& section) {
  if (section.Has("plan_cell")) section["plan_cell"].Number();
  if (section.Has("approach_clearance")) section["approach_clearance"].Number();
  if (section.Has("openings")) section["openings"].Bool();
}

// The nested form of `section`: its nested keys as they are, then every flat key at its new
// place. The sentinels become sections: plan_cell 0 -> "planner": null (off), > 0 -> the planner
// on with that cell; "openings": false -> "openings": null, true -> on; approach_clearance 0 ->
// "approach": null, > 0 -> on. A planner, openings or approach key whose section is off (or not
// switched on in this object) is dropped: with its part off it had no effect. null switches a
// part off for a merge patch and for a reader alike.
template <typename J>
J MigrateFlatIntervention(const J& section) {
  using Pointer = typename J::json_pointer;
  const auto& keys = FlatInterventionKeys();
  const auto is_flat = [&](const std::string& key) {
    return std::any_of(keys.begin(), keys.end(), [&](const FlatInterventionKey& k) { return key == k.flat; });
  };
  J out = J::object();
  for (const auto& item : section.items())
    if (!is_flat(item.key())) out[item.key()] = item.value();
  // The optional parts: on when the switch says so (an object, created if absent), off as null.
  const auto is_on = [&](const char* part) { return out.contains(Pointer(part)) && out[Pointer(part)].is_object(); };
  const auto switch_part = [&](const char* part, bool on) {
    if (!on)
      out[Pointer(part)] = nullptr;
    else if (!is_on(part))
      out[Pointer(part)] = J::object();
  };
  if (section.contains("plan_cell")) switch_part("/planner", section["plan_cell"].template get<double>() > 0.0);
  if (section.contains("openings")) switch_part("/escape/score/openings", section["openings"].template get<bool>());
  if (section.contains("approach_clearance"))
    switch_part("/schedule/approach", section["approach_clearance"].template get<double>() > 0.0);
  // A key of an optional part goes only into a part that is on (plan_cell and approach_clearance
  // themselves: only when they switched it on).
  const auto in_part_off = [&](const std::string& pointer) {
    for (const char* part : {"/planner", "/escape/score/openings", "/schedule/approach"})
      if (pointer.rfind(std::string(part) + "/", 0) == 0 && !is_on(part)) return true;
    return false;
  };
  for (const FlatInterventionKey& k : keys) {
    const std::string flat = k.flat;
    if (section.contains(flat) && flat != "openings" && !in_part_off(k.pointer)) out[Pointer(k.pointer)] = section[flat];
  }
  return out;
}

}  // namespace coopnav::detail
