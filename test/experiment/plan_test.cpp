// Experiment plans: the shipped plans load, cells and their resolved configs are what the plan
// says, and malformed plans are rejected with a message naming the file, field and value.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/experiment/plan.hpp"
#include "coopnav/train/config.hpp"
#include "coopnav/train/mappo_trainer.hpp"

using namespace coopnav;
namespace fs = std::filesystem;

namespace {
const std::string kData = std::string(COOPNAV_SOURCE_DIR) + "/data";

std::string WritePlan(const std::string& name, const std::string& text) {
  const std::string d = std::string(COOPNAV_BINARY_DIR) + "/test_runs/experiment_plans";
  fs::create_directories(d);
  const std::string path = d + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// A valid plan with absolute config paths; `patch` is merged into it.
std::string PlanText(const nlohmann::json& patch) {
  nlohmann::json j = {{"seeds", {1, 2}},
                      {"episodes", 3},
                      {"train_scenarios", {"maze_01"}},
                      {"eval", {{"scenarios", {"maze_01"}}, {"episodes", 2}}},
                      {"variants",
                       {{{"name", "full"}, {"config", kData + "/configs/paper.json"}},
                        {{"name", "mappo"}, {"config", kData + "/configs/mappo.json"}},
                        {{"name", "greedy"}, {"scripted", "greedy"}}}}};
  j.merge_patch(patch);
  return j.dump();
}
}  // namespace

TEST_CASE("The shipped experiment plans load and list their cells variant by seed", "[experiment][plan]") {
  const ExperimentPlan paper = LoadPlan(kData + "/experiments/paper.json");
  CHECK(paper.seeds == std::vector<std::uint64_t>{1, 2, 3});
  CHECK(paper.episodes == 1500);
  CHECK(paper.train_scenarios == std::vector<std::string>{"maze_05"});
  CHECK(paper.eval_scenarios == std::vector<std::string>{"maze_05", "maze_mix"});
  REQUIRE(paper.variants.size() == 14);
  CHECK(paper.variants[0].paper == "full");
  CHECK(paper.variants[1].name == "full_safety");
  CHECK(paper.variants[1].paper.empty());  // beyond the paper: no paper row to compare with
  CHECK(paper.variants[2].algorithm == "mappo");
  CHECK(paper.variants[3].algorithm == "mappo");
  CHECK(paper.variants[3].name == "mappo_safety");
  CHECK(paper.variants[4].name == "mappo_value_norm");
  CHECK(paper.variants[4].algorithm == "mappo");
  CHECK(paper.variants[5].name == "mappo_mlp");
  CHECK(paper.variants[5].paper.empty());
  CHECK(paper.variants[12].scripted == "greedy+intervention");
  CHECK(paper.variants[12].paper == "greedy+intervention");
  CHECK(paper.variants[13].scripted == "greedy+intervention+safety");
  // The plan's MAPPO is the recurrent one over the plan's MASAC window; its MLP row beside it.
  const MappoTrainConfig rmappo = ParseMappoTrainConfig(paper.variants[2].config_json, "mappo");
  CHECK(rmappo.rl.recurrent);
  CHECK(rmappo.rl.value_norm);
  CHECK(rmappo.rl.window == 8);
  CHECK(rmappo.rl.window == ParseTrainConfig(paper.variants[0].config_json, "full").rl.window);
  const MappoTrainConfig mlp = ParseMappoTrainConfig(paper.variants[5].config_json, "mappo_mlp");
  CHECK_FALSE(mlp.rl.recurrent);
  CHECK_FALSE(mlp.rl.value_norm);
  CHECK(mlp.rl.reward_scale == Approx(0.1));
  CHECK(mlp.rl.clip_ratio == Approx(0.2));  // the sweep's 0.1 is the recurrent one's
  CHECK(rmappo.rl.clip_ratio == Approx(0.1));
  CHECK(ParseMappoTrainConfig(paper.variants[4].config_json, "vn").rl.value_norm);
  CHECK_FALSE(ParseMappoTrainConfig(paper.variants[4].config_json, "vn").rl.recurrent);
  const auto cells = PlanCells(paper);
  REQUIRE(cells.size() == 42);
  CHECK(cells[7].variant == 2);
  CHECK(cells[7].seed == 2);
  CHECK(cells[7].dir == "cells/mappo/seed-2");

  const ExperimentPlan smoke = LoadPlan(kData + "/experiments/smoke.json");
  CHECK(PlanCells(smoke).size() == 6);

  // The recurrent MAPPO sweep: one factor at a time around configs/mappo.json.
  const ExperimentPlan sweep = LoadPlan(kData + "/experiments/mappo_sweep.json");
  REQUIRE(sweep.variants.size() == 9);
  CHECK(sweep.variants[0].name == "base");
  for (const auto& v : sweep.variants) CHECK(v.algorithm == "mappo");
  CHECK(ParseMappoTrainConfig(sweep.variants[2].config_json, "lr").rl.actor_lr == Approx(1e-3));
}

TEST_CASE("A cell's training config is the variant's config with the plan's overrides, budget and scenarios", "[experiment][plan]") {
  const ExperimentPlan smoke = LoadPlan(kData + "/experiments/smoke.json");
  const auto cells = PlanCells(smoke);
  const TrainConfig full = ParseTrainConfig(CellTrainConfigJson(smoke, cells[1]), "cell");
  CHECK(full.seed == 2);
  CHECK(full.episodes == 4);
  CHECK(full.curriculum.stages == std::vector<std::string>{"maze_01"});
  CHECK(full.train.final_eval.empty());
  CHECK(full.rl.hidden == 16);        // plan override
  CHECK(full.rl.tau == Approx(0.001));  // from paper.json
  CHECK(full.rl.moe);
  const MappoTrainConfig mappo = ParseMappoTrainConfig(CellTrainConfigJson(smoke, cells[2]), "cell");
  CHECK(mappo.seed == 1);
  CHECK(mappo.episodes == 4);
  CHECK(mappo.scenarios == std::vector<std::string>{"maze_01"});
  CHECK(mappo.rl.hidden == 16);
  CHECK(mappo.train.final_eval.empty());
  CHECK_THROWS_AS(CellTrainConfigJson(smoke, cells[4]), Error);  // scripted
  // The spec changes with anything that changes the result.
  ExperimentPlan other = smoke;
  other.eval_episodes = 3;
  CHECK(CellSpecJson(smoke, cells[0]) != CellSpecJson(other, cells[0]));
  CHECK(CellSpecJson(smoke, cells[0]) != CellSpecJson(smoke, cells[1]));
}

TEST_CASE("The ablation configs differ from paper.json only in their switches", "[experiment][plan]") {
  auto resolved = [](const std::string& file) {
    nlohmann::json j = nlohmann::json::parse(TrainConfigToJson(LoadTrainConfig(kData + "/configs/" + file)));
    j.erase("seed");
    j.erase("episodes");
    j["curriculum"].erase("stages");
    j["train"].erase("final_eval");
    return j;
  };
  const nlohmann::json paper = resolved("paper.json");
  auto diff_paths = [&](const std::string& file) {
    std::vector<std::string> paths;
    for (const auto& op : nlohmann::json::diff(paper, resolved(file))) paths.push_back(op["path"].get<std::string>());
    std::sort(paths.begin(), paths.end());
    return paths;
  };
  CHECK(diff_paths("variants/wo_moe.json") == std::vector<std::string>{"/rl/moe"});
  CHECK(diff_paths("variants/safety.json") == std::vector<std::string>{"/reward/w_safe", "/safety/enabled"});
  CHECK(diff_paths("variants/wo_demo.json") == std::vector<std::string>{"/rl/bc", "/rl/demo_buffers"});
  CHECK(diff_paths("variants/wo_intervention.json") == std::vector<std::string>{"/eval/intervention", "/intervention/enabled"});
  CHECK(diff_paths("variants/standard_masac.json") ==
        std::vector<std::string>{"/curriculum/safety_condition", "/eval/intervention", "/intervention/enabled", "/rl/bc",
                                 "/rl/demo_buffers", "/rl/moe"});
}

TEST_CASE("Malformed plans are rejected with the file, field and value", "[experiment][plan]") {
  struct Case {
    std::string name;
    nlohmann::json patch;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"no_seeds", {{"seeds", nullptr}}, "/: missing required key \"seeds\""},
      {"empty_seeds", {{"seeds", nlohmann::json::array()}}, "/seeds: expected at least one seed"},
      {"duplicate_seed", {{"seeds", {1, 1}}}, "/seeds/1: duplicate seed 1"},
      {"negative_seed", {{"seeds", {-1}}}, "/seeds/0"},
      {"episodes_zero", {{"episodes", 0}}, "/episodes"},
      {"episodes_string", {{"episodes", "10"}}, "/episodes"},
      {"unknown_key", {{"episode", 3}}, "/episode: unknown key"},
      {"unknown_train_scenario", {{"train_scenarios", {"maze_99"}}}, "/train_scenarios/0: scenario 'maze_99' does not load"},
      {"empty_eval", {{"eval", {{"scenarios", nlohmann::json::array()}}}}, "/eval/scenarios: expected a non-empty list"},
      {"duplicate_eval", {{"eval", {{"scenarios", {"maze_01", "maze_01"}}}}}, "/eval/scenarios/1: duplicate entry 'maze_01'"},
      {"eval_episodes_zero", {{"eval", {{"episodes", 0}}}}, "/eval/episodes"},
      {"unknown_eval_key", {{"eval", {{"seed", 3}}}}, "/eval/seed: unknown key"},
      {"overrides_not_object", {{"overrides", {{"masac", 3}}}}, "/overrides/masac: expected an object"},
      {"overrides_unknown_algorithm", {{"overrides", {{"ppo", nlohmann::json::object()}}}}, "/overrides/ppo: unknown key"},
      {"bad_override_value",
       {{"overrides", {{"masac", {{"rl", {{"hidden", -4}}}}}}}},
       "variant 'full' (" + kData + "/configs/paper.json + plan overrides): /rl/hidden"},
      {"unknown_override_key", {{"overrides", {{"mappo", {{"rl", {{"hiden", 4}}}}}}}}, "variant 'mappo'"},
      {"no_variants", {{"variants", nlohmann::json::array()}}, "/variants: expected at least one variant"},
      {"missing_config",
       {{"variants", {{{"name", "x"}, {"config", "no_such_config.json"}}}}},
       "/variants/0/config: 'no_such_config.json': no such file"},
      {"config_and_scripted",
       {{"variants", {{{"name", "x"}, {"config", kData + "/configs/paper.json"}, {"scripted", "greedy"}}}}},
       "/variants/0: expected exactly one of \"config\""},
      {"bad_scripted", {{"variants", {{{"name", "x"}, {"scripted", "astar"}}}}}, "/variants/0/scripted: expected one of random, greedy, greedy+intervention, greedy+intervention+safety, got \"astar\""},
      {"bad_name", {{"variants", {{{"name", "a/b"}, {"scripted", "greedy"}}}}}, "/variants/0/name: 'a/b'"},
      {"duplicate_name",
       {{"variants", {{{"name", "g"}, {"scripted", "greedy"}}, {{"name", "g"}, {"scripted", "random"}}}}},
       "/variants/1/name: duplicate variant name 'g'"},
      {"bad_paper_row", {{"variants", {{{"name", "g"}, {"scripted", "greedy"}, {"paper", "ppo"}}}}}, "/variants/0/paper: expected one of"},
      {"scripted_with_overrides",
       {{"variants", {{{"name", "g"}, {"scripted", "greedy"}, {"overrides", nlohmann::json::object()}}}}},
       "/variants/0/overrides: a scripted variant takes no config overrides"},
  };
  for (const Case& c : cases) {
    INFO(c.name);
    const std::string path = WritePlan(c.name + ".json", PlanText(c.patch));
    try {
      LoadPlan(path);
      FAIL("accepted " << c.name);
    } catch (const Error& e) {
      const std::string msg = e.what();
      INFO(msg);
      CHECK(msg.find(path) == 0);
      CHECK(msg.find(c.expected) != std::string::npos);
      CHECK(msg.find('\n') == std::string::npos);
    }
  }
  // Not JSON at all, and a missing file.
  const std::string truncated = WritePlan("truncated.json", "{\"seeds\": [1,");
  CHECK_THROWS_WITH(LoadPlan(truncated), Catch::Contains(truncated));
  CHECK_THROWS_AS(LoadPlan(WritePlan("x", "") + ".missing"), Error);
}
