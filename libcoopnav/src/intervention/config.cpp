#include "coopnav/intervention/config.hpp"

#include "core/json.hpp"
#include "intervention/config_migration.hpp"

namespace coopnav {

InterventionConfig PaperIntervention() { return InterventionConfig{}; }

InterventionConfig ShippedIntervention() {
  InterventionConfig c;
  c.diagnosis.stall = true;
  c.schedule.max_override = 400;
  c.schedule.sight_beyond_range = true;
  c.schedule.graded_release = true;
  c.schedule.approach = ApproachConfig{4.0};
  c.escape.score.openings = OpeningsConfig{6.0, 0.35};
  c.planner = PlannerConfig{};
  c.action.speed = 1.0;
  return c;
}

const std::vector<std::pair<std::string, InterventionConfig>>& InterventionPresets() {
  static const std::vector<std::pair<std::string, InterventionConfig>> presets = {
      {"paper", PaperIntervention()}, {"shipped", ShippedIntervention()}};
  return presets;
}

namespace {

// Checks every flat "intervention" object below `view` (the strict parse, for its messages).
void CheckFlatSections(const detail::JsonView& view) {
  const detail::Json& j = view.json();
  if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) CheckFlatSections(view[i]);
  } else if (j.is_object()) {
    for (const auto& item : j.items()) {
      const detail::JsonView child = view[item.key()];
      if (item.key() == "intervention" && detail::IsFlatIntervention(item.value()))
        detail::CheckFlatSwitches(child);
      else
        CheckFlatSections(child);
    }
  }
}

// Rewrites every flat "intervention" object below `node` in place.
void MigrateIn(nlohmann::ordered_json* node) {
  if (node->is_array()) {
    for (auto& element : *node) MigrateIn(&element);
    return;
  }
  if (!node->is_object()) return;
  for (auto& item : node->items()) {
    if (item.key() == "intervention" && detail::IsFlatIntervention(item.value()))
      item.value() = detail::MigrateFlatIntervention(item.value());
    else
      MigrateIn(&item.value());
  }
}

}  // namespace

std::string MigrateInterventionConfigText(const std::string& text, const std::string& source) {
  const detail::Json strict = detail::ParseJsonStrict(text, source);  // the project's strict reading and its messages
  CheckFlatSections(detail::JsonView(strict, source));
  nlohmann::ordered_json doc = nlohmann::ordered_json::parse(text);  // the file's key order kept
  MigrateIn(&doc);
  return doc.dump(2) + "\n";
}

}  // namespace coopnav
