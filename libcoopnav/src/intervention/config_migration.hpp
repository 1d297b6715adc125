// The flat "intervention" section of earlier releases (52 keys side by side, parts switched off
// by sentinels) and its one migration to the nested form of intervention/config.hpp
// (docs/intervention.md, "Configuration: the flat form"). Old run directories, checkpoints and
// user configs keep loading through it; `coopnav-inspect migrate-config` rewrites a file with it.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/json.hpp"

namespace coopnav::detail {

// A flat key and where it lives now (a path of keys below "intervention").
struct FlatInterventionKey {
  const char* flat;
  std::array<const char*, 4> path;  // nullptr-terminated
};

// Every flat key but "enabled" (which kept its place). The switches (plan_cell, openings,
// approach_clearance) are handled by MigrateFlatIntervention itself.
inline const std::vector<FlatInterventionKey>& FlatInterventionKeys() {
  static const std::vector<FlatInterventionKey> keys = {
      {"hover_span", {"diagnosis", "hover_span"}},
      {"block_distance", {"diagnosis", "block_distance"}},
      {"min_progress", {"diagnosis", "min_progress"}},
      {"block_reading", {"diagnosis", "block_reading"}},
      {"wander_distance", {"diagnosis", "wander_distance"}},
      {"wander_span", {"diagnosis", "wander_span"}},
      {"stall", {"diagnosis", "stall"}},
      {"goal_margin", {"diagnosis", "goal_margin"}},
      {"duration", {"schedule", "duration"}},
      {"cooldown", {"schedule", "cooldown"}},
      {"max_level", {"schedule", "max_level"}},
      {"escalation_progress", {"schedule", "escalation_progress"}},
      {"release_on_goal_visible", {"schedule", "release_on_goal_visible"}},
      {"min_override", {"schedule", "min_override"}},
      {"hold_until_goal_visible", {"schedule", "hold_until_goal_visible"}},
      {"max_override", {"schedule", "max_override"}},
      {"graded_release", {"schedule", "graded_release"}},
      {"sight_beyond_range", {"schedule", "sight_beyond_range"}},
      {"approach_clearance", {"schedule", "approach", "clearance"}},
      {"half_width", {"corridor", "half_width"}},
      {"contact_half_width", {"corridor", "contact_half_width"}},
      {"num_candidates", {"escape", "score", "num_candidates"}},
      {"probe_near", {"escape", "score", "probes", "near"}},
      {"probe_far", {"escape", "score", "probes", "far"}},
      {"probe_step", {"escape", "score", "probes", "step"}},
      {"probe_radius", {"escape", "score", "probes", "radius"}},
      {"w_novelty", {"escape", "score", "weights", "novelty"}},
      {"w_clearance", {"escape", "score", "weights", "clearance"}},
      {"w_penalty", {"escape", "score", "weights", "penalty"}},
      {"dead_end_clearance", {"escape", "score", "dead_end", "clearance"}},
      {"dead_end_count", {"escape", "score", "dead_end", "count"}},
      {"clearance_horizon", {"escape", "score", "clearance_horizon"}},
      {"goal_regress", {"escape", "score", "goal_regress"}},
      {"openings", {"escape", "score", "openings"}},
      {"opening_depth", {"escape", "score", "openings", "depth"}},
      {"opening_half_width", {"escape", "score", "openings", "half_width"}},
      {"replan_clearance", {"escape", "replan_clearance"}},
      {"rescore_each_step", {"escape", "rescore_each_step"}},
      {"switch_margin", {"escape", "switch_margin"}},
      {"motion_decay", {"escape", "motion_decay"}},
      {"plan_cell", {"planner", "cell"}},
      {"plan_clearance", {"planner", "clearance"}},
      {"plan_margin", {"planner", "margin"}},
      {"plan_lookahead", {"planner", "lookahead"}},
      {"plan_every", {"planner", "every"}},
      {"plan_skip_teammates", {"planner", "skip_teammates"}},
      {"speed", {"action", "speed"}},
      {"altitude_gain", {"action", "altitude_gain"}},
  };
  return keys;
}

// The dead-end weights moved one level deeper than the table's four-key paths allow.
inline const std::vector<std::pair<const char*, const char*>>& FlatDeadEndWeights() {
  static const std::vector<std::pair<const char*, const char*>> keys = {
      {"dead_w_novelty", "novelty"}, {"dead_w_clearance", "clearance"}, {"dead_w_penalty", "penalty"}};
  return keys;
}

// True if `section` (the object under "intervention") holds any flat key.
template <typename J>
bool IsFlatIntervention(const J& section) {
  if (!section.is_object()) return false;
  for (const auto& k : FlatInterventionKeys())
    if (section.contains(k.flat)) return true;
  for (const auto& k : FlatDeadEndWeights())
    if (section.contains(k.first)) return true;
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
  J out = J::object();
  const auto is_flat = [](const std::string& key) {
    for (const auto& k : FlatInterventionKeys())
      if (key == k.flat) return true;
    for (const auto& k : FlatDeadEndWeights())
      if (key == k.first) return true;
    return false;
  };
  for (const auto& item : section.items())
    if (!is_flat(item.key())) out[item.key()] = item.value();
  // Switches first: whether each optional part is on.
  const auto section_on = [&](const char* a, const char* b, const char* c) -> J* {
    J* node = &out;
    for (const char* key : {a, b, c}) {
      if (key == nullptr) break;
      if (!node->is_object() || !node->contains(key)) return nullptr;
      node = &(*node)[key];
    }
    return node->is_object() ? node : nullptr;
  };
  const auto ensure = [&](std::initializer_list<const char*> path) -> J& {
    J* node = &out;
    for (const char* key : path) {
      if (!node->contains(key) || !(*node)[key].is_object()) (*node)[key] = J::object();
      node = &(*node)[key];
    }
    return *node;
  };
  const auto set_null = [&](std::initializer_list<const char*> parent, const char* key) { ensure(parent)[key] = nullptr; };
  if (section.contains("plan_cell")) {
    const double cell = section["plan_cell"].template get<double>();
    if (cell > 0.0)
      ensure({"planner"})["cell"] = section["plan_cell"];
    else
      out["planner"] = nullptr;
  }
  if (section.contains("openings")) {
    if (section["openings"].template get<bool>())
      ensure({"escape", "score", "openings"});
    else
      set_null({"escape", "score"}, "openings");
  }
  if (section.contains("approach_clearance")) {
    const double clearance = section["approach_clearance"].template get<double>();
    if (clearance > 0.0)
      ensure({"schedule", "approach"})["clearance"] = section["approach_clearance"];
    else
      set_null({"schedule"}, "approach");
  }
  for (const auto& k : FlatInterventionKeys()) {
    const std::string flat = k.flat;
    if (!section.contains(flat) || flat == "plan_cell" || flat == "openings" || flat == "approach_clearance") continue;
    // A key of an optional part: only into a part that is on.
    const bool optional_part = flat.rfind("plan_", 0) == 0 || flat.rfind("opening_", 0) == 0;
    if (optional_part) {
      J* part = flat.rfind("plan_", 0) == 0 ? section_on("planner", nullptr, nullptr)
                                             : section_on("escape", "score", "openings");
      if (part == nullptr) continue;
      (*part)[k.path[flat.rfind("plan_", 0) == 0 ? 1 : 3]] = section[flat];
      continue;
    }
    J* node = &out;
    int depth = 0;
    while (depth + 1 < 4 && k.path[depth + 1] != nullptr) {
      const char* key = k.path[depth];
      if (!node->contains(key) || !(*node)[key].is_object()) (*node)[key] = J::object();
      node = &(*node)[key];
      ++depth;
    }
    (*node)[k.path[depth]] = section[flat];
  }
  for (const auto& k : FlatDeadEndWeights())
    if (section.contains(k.first)) ensure({"escape", "score", "dead_end", "weights"})[k.second] = section[k.first];
  return out;
}

}  // namespace coopnav::detail
