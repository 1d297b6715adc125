#include "coopnav/intervention/config.hpp"

#include "coopnav/core/error.hpp"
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

void MigrateIn(nlohmann::ordered_json* node, const std::string& source, const std::string& pointer) {
  if (node->is_array()) {
    for (std::size_t i = 0; i < node->size(); ++i) MigrateIn(&(*node)[i], source, pointer + "/" + std::to_string(i));
    return;
  }
  if (!node->is_object()) return;
  for (auto& item : node->items()) {
    const std::string where = pointer + "/" + item.key();
    if (item.key() == "intervention" && detail::IsFlatIntervention(item.value())) {
      // The switches must have the types the flat reader required.
      for (const char* key : {"plan_cell", "approach_clearance"})
        if (item.value().contains(key) && !item.value()[key].is_number())
          throw Error(source + ": " + where + "/" + key + ": expected a number");
      if (item.value().contains("openings") && !item.value()["openings"].is_boolean())
        throw Error(source + ": " + where + "/openings: expected true or false");
      item.value() = detail::MigrateFlatIntervention(item.value());
    } else {
      MigrateIn(&item.value(), source, where);
    }
  }
}

}  // namespace

std::string MigrateInterventionConfigText(const std::string& text, const std::string& source) {
  detail::ParseJsonStrict(text, source);  // the project's strict reading and its messages
  nlohmann::ordered_json doc = nlohmann::ordered_json::parse(text);
  MigrateIn(&doc, source, "");
  return doc.dump(2) + "\n";
}

}  // namespace coopnav
