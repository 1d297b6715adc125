// The intervention's configuration: one section per part, an absent optional section = that
// part off. The default is the paper's S8 (PaperIntervention); named presets are the configs a
// file names with "preset" (docs/intervention.md, "Configuration"):
//   "intervention": {"preset": "shipped", "schedule": {"max_override": 300}}
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "coopnav/intervention/diagnosis.hpp"
#include "coopnav/intervention/override_action.hpp"
#include "coopnav/intervention/override_schedule.hpp"
#include "coopnav/intervention/planned_escape.hpp"
#include "coopnav/intervention/scored_escape.hpp"
#include "coopnav/obs/scan_geometry.hpp"

namespace coopnav {

struct InterventionConfig {
  bool enabled = true;                   // the override of S8; off = diagnose and penalise only
  BodyCorridor corridor;                 // the body corridor of clearances and line of sight
  DiagnosisConfig diagnosis;
  ScheduleConfig schedule;
  ScoredEscapeConfig escape;             // the scored escape, always the last strategy
  std::optional<PlannerConfig> planner;  // the planned escape, tried first; absent = off
  OverrideActionConfig action;
};

// S8 as the paper and SPEC give it (the default-constructed config).
InterventionConfig PaperIntervention();
// The options the shipped team flies with (data/policies/builtin): the paper's escape plus
// C_stall, sight beyond the LiDAR range, opening candidates, the approach, the graded release,
// the planned escape on the sensed map and full override speed (docs/intervention.md, "Presets").
InterventionConfig ShippedIntervention();
// The presets by name, as config files name them.
const std::vector<std::pair<std::string, InterventionConfig>>& InterventionPresets();

}  // namespace coopnav

namespace coopnav {

// Rewrites every "intervention" object of a JSON document (`text`, named `source` in errors)
// written in the flat form of earlier releases into the nested form, keeping every other key and
// the keys' order; a document without a flat section comes back unchanged in content. What
// `coopnav-inspect migrate-config` writes (docs/intervention.md, "Configuration: the flat form").
std::string MigrateInterventionConfigText(const std::string& text, const std::string& source);

}  // namespace coopnav
