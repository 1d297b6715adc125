// TrainFromConfig checks the whole config, every scenario it names included, before it creates
// or writes anything in the run directory (issue 21).
#include <catch2/catch.hpp>

#include <filesystem>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/train/config.hpp"
#include "coopnav/train/run.hpp"
#include "support/tiny_trainer.hpp"

using namespace coopnav;
namespace fs = std::filesystem;

namespace {
// A valid one-stage config on maze_01 with `extra` merged in (a JSON object's members, or "").
std::string Config(const std::string& extra) {
  return R"({"episodes": 1, "obs": {"history": 4}, "rl": {"window": 4, "hidden": 16, "critic_hidden": 16, "num_experts": 2})" +
         (extra.empty() ? std::string() : ", " + extra) + "}";
}
}  // namespace

TEST_CASE("A config naming a scenario that does not load is refused before the run directory is created", "[train][config][malformed]") {
  const std::string d = coopnav::test::TempDir("run_scenarios");
  // A 3-agent scenario file and one that does not validate.
  const std::string three = d + "/three.json", bad = d + "/bad_scene.json";
  WriteFileAtomic(three, R"({"name":"three","type":"basic","bounds":{"min":[0,0,0],"max":[20,20,3]},
    "pairs":[{"starts":[[2,4],[2,10],[2,16]],"goals":[[18,4],[18,10],[18,16]]}]})");
  WriteFileAtomic(bad, R"({"name":"bad","type":"basic","bounds":{"min":[0,0,0],"max":[20,20,3]},
    "pairs":[{"starts":[[2,4],[2,4]],"goals":[[18,4],[18,16]]}]})");
  const struct {
    std::string config, message;
  } cases[] = {
      {Config(R"("train": {"final_eval": ["maze_mix", "no_such_maze"]})"),
       "cfg.json: /train/final_eval/1: scenario 'no_such_maze' does not load: no_such_maze: no such file and not a built-in scenario"},
      {Config(R"("curriculum": {"stages": ["maze_01", "maze_99"]})"), "cfg.json: /curriculum/stages/1: scenario 'maze_99' does not load"},
      {Config(R"("curriculum": {"stages": ["maze_01", ")" + bad + R"("]})"),
       "cfg.json: /curriculum/stages/1: scenario '" + bad + "' does not load: " + bad +
           ": /pairs/0/starts/1: start is 0 m from agent 0's start"},
      {Config(R"("curriculum": {"stages": ["maze_01", ")" + three + R"("]})"),
       "cfg.json: /curriculum/stages/1: scenario '" + three +
           "' has 3 agents; the first training scenario, maze_01 (/curriculum/stages/0), has 2"},
      {Config(R"("train": {"final_eval": [")" + three + R"("]})"),
       "cfg.json: /train/final_eval/0: scenario '" + three + "' has 3 agents; the first training scenario, maze_01 (the default), has 2"},
      {Config(R"("curriculum": {"stages": ["generated:basic:1-5"]})"),
       "cfg.json: /curriculum/stages/0: scenario 'generated:basic:1-5' does not load: generated:basic:1-5 is a pool of several scenarios"},
      {Config(R"("curriculum": {"stages": [")" + three + R"("], "variety": ["generated:basic:1-3"]})"),
       "cfg.json: /curriculum/variety/0: scenario 'generated:basic:1-3' has 2 agents"},
      {Config(R"("train": {"final_eval": ["generated:test:9-3"]})"),
       "cfg.json: /train/final_eval/0: scenario 'generated:test:9-3' does not load: scenario pool"},
      {R"({"algorithm": "mappo", "episodes": 1, "scenarios": ["maze_01", "maze_77"]})", "cfg.json: /scenarios/1: scenario 'maze_77' does not load"},
      {R"({"algorithm": "mappo", "episodes": 1, "train": {"final_eval": ["nowhere.json"]}})",
       "cfg.json: /train/final_eval/0: scenario 'nowhere.json' does not load"},
  };
  for (const auto& c : cases) {
    INFO(c.config);
    const std::string run = d + "/run";
    REQUIRE_THROWS_WITH(TrainFromConfig(c.config, "cfg.json", run, TrainRunOptions{}, nullptr, {}),
                        Catch::StartsWith(c.message));
    CHECK_FALSE(fs::exists(run));  // nothing created, nothing written
  }
  // The same configs with the names fixed train, so the cases above fail only on their name.
  const std::string ok = d + "/ok";
  TrainRunOptions one;
  one.episodes = 1;
  REQUIRE_NOTHROW(TrainFromConfig(Config(R"("curriculum": {"stages": ["maze_01"], "eval_interval": 100, "eval_episodes": 1},
                                             "train": {"final_eval": ["maze_mix"]})"),
                                  "cfg.json", ok, one, nullptr, {}));
  CHECK(fs::exists(ok + "/policy.safetensors"));
}
