#include <catch2/catch.hpp>

#include <string>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/intervention/config.hpp"
#include "coopnav/task/config.hpp"
#include "intervention/config_json.hpp"

using namespace coopnav;

namespace {

// The shipped team's intervention section as the flat form wrote it (data/policies/builtin/
// config.json before the nested form): 51 keys.
const char* kShippedFlat = R"({"altitude_gain": 1.0, "block_distance": 4.0, "block_reading": 0.25,
  "clearance_horizon": 4.0, "contact_half_width": 0.0, "cooldown": 10, "dead_end_clearance": 1.5,
  "dead_end_count": 11, "dead_w_clearance": 2.0, "dead_w_novelty": 0.2, "dead_w_penalty": 0.0, "duration": 15,
  "enabled": true, "escalation_progress": 1.0, "goal_margin": 0.5, "goal_regress": 1.0, "half_width": 0.5,
  "hold_until_goal_visible": true, "hover_span": 0.8, "max_level": 4, "max_override": 400, "min_override": 5,
  "min_progress": 0.02, "motion_decay": 0.95, "num_candidates": 16, "opening_depth": 6.0, "openings": true,
  "probe_far": 4.0, "probe_near": 1.0, "probe_radius": 0.45, "probe_step": 1.0, "release_on_goal_visible": true,
  "replan_clearance": 1.0, "rescore_each_step": true, "sight_beyond_range": true, "speed": 1.0, "stall": true,
  "switch_margin": 0.15, "w_clearance": 1.0, "w_novelty": 1.0, "w_penalty": 0.5, "wander_distance": 8.0,
  "wander_span": 4.0, "opening_half_width": 0.35, "approach_clearance": 4.0, "plan_cell": 0.25,
  "plan_clearance": 0.35, "plan_margin": 1.0, "plan_lookahead": 2.0, "plan_every": 5, "graded_release": true})";

std::string JsonOf(const InterventionConfig& c) { return detail::ConfigJson(c).dump(); }

}  // namespace

TEST_CASE("The default intervention is the paper's S8: no optional part on", "[intervention][config]") {
  const InterventionConfig c;
  CHECK(c.enabled);
  CHECK_FALSE(c.planner.has_value());
  CHECK_FALSE(c.escape.score.openings.has_value());
  CHECK_FALSE(c.schedule.approach.has_value());
  CHECK_FALSE(c.diagnosis.stall);
  CHECK(c.schedule.duration == 15);
  CHECK(c.schedule.cooldown == 10);
  CHECK(c.escape.score.num_candidates == 16);
  CHECK(c.escape.score.dead_end.count == 11);
  CHECK(c.action.speed == 0.8);
  CHECK(JsonOf(PaperIntervention()) == JsonOf(c));
  // Absent optional sections are not written, so a written config reads back the same.
  const detail::Json written = detail::ConfigJson(c);
  CHECK_FALSE(written.contains("planner"));
  CHECK_FALSE(written["schedule"].contains("approach"));
  CHECK(JsonOf(ParseInterventionConfig(written.dump(), "w.json")) == JsonOf(c));
}

TEST_CASE("A preset is read first and the other keys over it, an unknown one is refused by name", "[intervention][config]") {
  CHECK(JsonOf(ParseInterventionConfig(R"({"preset": "shipped"})", "p.json")) == JsonOf(ShippedIntervention()));
  CHECK(JsonOf(ParseInterventionConfig(R"({"preset": "paper"})", "p.json")) == JsonOf(PaperIntervention()));
  const InterventionConfig c =
      ParseInterventionConfig(R"({"schedule": {"max_override": 300}, "preset": "shipped", "planner": null})", "p.json");
  CHECK(c.schedule.max_override == 300);
  CHECK_FALSE(c.planner.has_value());
  CHECK(c.escape.score.openings.has_value());  // the rest of the preset stays
  CHECK_THROWS_WITH(ParseInterventionConfig(R"({"preset": "fastest"})", "p.json"),
                    Catch::Contains("p.json") && Catch::Contains("/preset") && Catch::Contains("fastest") &&
                        Catch::Contains("shipped"));
  // Each preset round-trips through the resolved form a run writes.
  for (const auto& [name, preset] : InterventionPresets()) {
    INFO(name);
    CHECK(JsonOf(ParseInterventionConfig(JsonOf(preset), "r.json")) == JsonOf(preset));
  }
}

TEST_CASE("An optional section present switches its part on with its defaults, null switches it off", "[intervention][config]") {
  const InterventionConfig on = ParseInterventionConfig(R"({"planner": {}, "escape": {"score": {"openings": {"depth": 5}}}})", "o.json");
  REQUIRE(on.planner.has_value());
  CHECK(on.planner->cell == 0.25);
  REQUIRE(on.escape.score.openings.has_value());
  CHECK(on.escape.score.openings->depth == 5.0);
  CHECK(on.escape.score.openings->half_width == 0.0);
  TaskConfig base;
  base.intervention = ShippedIntervention();
  const TaskConfig off = PatchTaskConfig(base, R"({"intervention": {"planner": null, "schedule": {"approach": null}}})", "off.json");
  CHECK_FALSE(off.intervention.planner.has_value());
  CHECK_FALSE(off.intervention.schedule.approach.has_value());
  CHECK(off.intervention.diagnosis.stall);
  // A patch that names a field of a part keeps the part's other values.
  const TaskConfig margin = PatchTaskConfig(base, R"({"intervention": {"planner": {"margin": 0.5}}})", "m.json");
  CHECK(margin.intervention.planner->margin == 0.5);
  CHECK(margin.intervention.planner->cell == 0.25);
  CHECK_THROWS_WITH(ParseInterventionConfig(R"({"planner": {"cel": 0.25}})", "u.json"),
                    Catch::Contains("u.json") && Catch::Contains("/planner/cel"));
}

TEST_CASE("The flat form of earlier releases reads as before, the shipped team's 51 keys are the shipped preset",
          "[intervention][config]") {
  const InterventionConfig flat = ParseInterventionConfig(kShippedFlat, "builtin.json");
  CHECK(JsonOf(flat) == JsonOf(ShippedIntervention()));
  // The sentinels of the flat form switch the optional parts off.
  const InterventionConfig paper = ParseInterventionConfig(
      R"({"plan_cell": 0, "plan_margin": 0.7, "openings": false, "opening_depth": 3, "approach_clearance": 0, "duration": 20})",
      "old.json");
  CHECK_FALSE(paper.planner.has_value());
  CHECK_FALSE(paper.escape.score.openings.has_value());
  CHECK_FALSE(paper.schedule.approach.has_value());
  CHECK(paper.schedule.duration == 20);
  // Each flat key lands where it lives now.
  const InterventionConfig moved = ParseInterventionConfig(
      R"({"hover_span": 0.7, "probe_radius": 0.2, "dead_w_clearance": 3, "w_penalty": 0.4, "contact_half_width": 0.3,
          "plan_cell": 0.5, "plan_every": 7, "plan_skip_teammates": true, "openings": true, "opening_half_width": 0.4,
          "speed": 0.9, "motion_decay": 0.9, "replan_clearance": 0.8})",
      "old.json");
  CHECK(moved.diagnosis.hover_span == 0.7);
  CHECK(moved.escape.score.probes.radius == 0.2);
  CHECK(moved.escape.score.dead_end.weights.clearance == 3.0);
  CHECK(moved.escape.score.weights.penalty == 0.4);
  CHECK(moved.corridor.contact_half_width == 0.3);
  REQUIRE(moved.planner.has_value());
  CHECK(moved.planner->cell == 0.5);
  CHECK(moved.planner->every == 7);
  CHECK(moved.planner->skip_teammates);
  REQUIRE(moved.escape.score.openings.has_value());
  CHECK(moved.escape.score.openings->half_width == 0.4);
  CHECK(moved.action.speed == 0.9);
  CHECK(moved.escape.motion_decay == 0.9);
  CHECK(moved.escape.replan_clearance == 0.8);
  // Bad values are still refused, naming the file and the key.
  CHECK_THROWS_WITH(ParseInterventionConfig(R"({"duration": 0})", "old.json"),
                    Catch::Contains("old.json") && Catch::Contains("duration"));
  CHECK_THROWS_WITH(ParseInterventionConfig(R"({"plan_cell": "fine"})", "old.json"),
                    Catch::Contains("old.json") && Catch::Contains("/plan_cell"));
  CHECK_THROWS_WITH(ParseInterventionConfig(R"({"duration": 15, "nonsense": 1})", "old.json"),
                    Catch::Contains("old.json") && Catch::Contains("nonsense"));
}

TEST_CASE("MigrateInterventionConfigText rewrites flat sections in place and keeps everything else", "[intervention][config]") {
  const std::string text = R"({"description": "d", "base": "safety.json", "intervention": {"stall": true, "plan_cell": 0.25},
    "eval": {"intervention": true}})";
  const detail::Json migrated = detail::Json::parse(MigrateInterventionConfigText(text, "t.json"));
  CHECK(migrated["description"] == "d");
  CHECK(migrated["base"] == "safety.json");
  CHECK(migrated["eval"]["intervention"] == true);  // a switch, not a section
  CHECK(migrated["intervention"]["diagnosis"]["stall"] == true);
  CHECK(migrated["intervention"]["planner"]["cell"] == 0.25);
  // A nested file comes back as it was, in content.
  CHECK(detail::Json::parse(MigrateInterventionConfigText(migrated.dump(), "n.json")) == migrated);
  CHECK_THROWS_WITH(MigrateInterventionConfigText("{\"intervention\": {\"openings\": 1}}", "t.json"),
                    Catch::Contains("t.json") && Catch::Contains("/intervention/openings"));
  CHECK_THROWS_WITH(MigrateInterventionConfigText("{\"intervention\": ", "t.json"), Catch::Contains("t.json"));
}

TEST_CASE("Every config file in data/ is in the nested form", "[intervention][config]") {
  for (const char* file : {"/data/policies/builtin/config.json", "/data/configs/task.json", "/data/configs/escape.json",
                           "/data/configs/plan.json", "/data/configs/doors.json", "/data/configs/eval/shipped_on.json",
                           "/data/configs/eval/scripted_shipped.json"}) {
    INFO(file);
    const std::string text = ReadFile(std::string(COOPNAV_SOURCE_DIR) + file);
    CHECK(detail::Json::parse(MigrateInterventionConfigText(text, file)) == detail::Json::parse(text));
  }
  // The shipped team names its preset.
  const auto builtin = detail::Json::parse(ReadFile(std::string(COOPNAV_SOURCE_DIR) + "/data/policies/builtin/config.json"));
  CHECK(builtin["intervention"] == detail::Json({{"preset", "shipped"}}));
}
