// TrainFromConfig checks the whole config, every scenario it names included, before it creates
// or writes anything in the run directory (issue 21).
#include <catch2/catch.hpp>

#include <filesystem>
#include <memory>
#include <utility>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/task/nav_env.hpp"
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

namespace {
// TrainFromConfig of `config_json` for `episodes` episodes into `run`, then EvalTeam::FromRun of
// the run evaluated twice on `scenario`: the report of a fresh team and of the same team again.
std::pair<RolloutReport, RolloutReport> TrainAndEvaluate(const std::string& config_json, const std::string& run,
                                                         int episodes, const std::string& scenario,
                                                         TrainRunSummary* summary, std::unique_ptr<EvalTeam>* team) {
  TrainRunOptions options;
  options.episodes = episodes;
  *summary = TrainFromConfig(config_json, "cfg.json", run, options);
  *team = EvalTeam::FromRun(run);
  const RolloutReport a = (*team)->Evaluate(scenario, 2, 5, (*team)->default_intervention());
  const RolloutReport b = (*team)->Evaluate(scenario, 2, 5, (*team)->default_intervention());
  return {a, b};
}

// TrainedTeam::Load of `run` against the EvalTeam `team` loaded from it (report `a` of 2 episodes
// on `scenario` from seed 5): the same configs and report, and both of its policies act.
void CheckTrainedTeam(const std::string& run, const std::string& algorithm, const std::string& scenario,
                      EvalTeam& team, const RolloutReport& a) {
  std::unique_ptr<TrainedTeam> trained = TrainedTeam::Load(run);
  CHECK(trained->algorithm() == algorithm);
  CHECK(trained->policy(true).name() == algorithm);
  CHECK(trained->policy(false).name() == algorithm);
  CHECK(trained->default_intervention() == team.default_intervention());
  CHECK(SimConfigToJson(trained->sim()) == SimConfigToJson(team.sim()));
  CHECK(TaskConfigToJson(trained->task()) == TaskConfigToJson(team.task()));
  CHECK(team.trained()->algorithm() == algorithm);
  NavEnv env(trained->sim(), trained->task());
  const MultiAgentObs& obs = env.Reset(1, env.ScenarioIndex(scenario), 0);
  CHECK(trained->num_agents() == env.num_agents());
  Rng rng(0);
  Eigen::MatrixX3d deterministic, again, sampled;
  trained->policy(true).Act(obs, rng, &deterministic);
  trained->policy(true).Act(obs, rng, &again);
  trained->policy(false).Act(obs, rng, &sampled);
  CHECK(deterministic.rows() == env.num_agents());
  CHECK(deterministic == again);
  CHECK(sampled != deterministic);
  CHECK(sampled.cwiseAbs().maxCoeff() <= 1.0);
  // EvalTeam::FromTeam of a loaded team flies what EvalTeam::FromRun flies.
  std::unique_ptr<EvalTeam> from_team = EvalTeam::FromTeam(std::move(trained));
  CHECK(from_team->name() == algorithm);
  CHECK(RolloutReportJson(from_team->Evaluate(scenario, 2, 5, from_team->default_intervention())) == RolloutReportJson(a));
  CHECK(EvalTeam::Scripted("greedy")->trained() == nullptr);
}
}  // namespace

TEST_CASE("TrainFromConfig runs a MASAC config and EvalTeam flies the policy it wrote", "[train][run][smoke]") {
  const std::string d = coopnav::test::TempDir("run_masac_smoke");
  TrainConfig c = coopnav::test::TinyConfig(d);
  c.episodes = 2;
  TrainRunSummary s;
  std::unique_ptr<EvalTeam> team;
  const auto [a, b] = TrainAndEvaluate(TrainConfigToJson(c), d + "/run", 2, c.curriculum.stages.front(), &s, &team);
  CHECK(s.algorithm == "masac");
  CHECK(s.episodes == 2);
  CHECK_FALSE(s.interrupted);
  CHECK(s.env_steps > 0);
  CHECK(fs::exists(d + "/run/policy.safetensors"));
  CHECK(team->name() == "masac");
  CHECK(team->default_intervention() == c.eval.intervention);
  CHECK(a.policy == "masac");
  CHECK(a.records.size() == 2);
  // Deterministic actors: the same team flies the same episodes again.
  CHECK(RolloutReportJson(a) == RolloutReportJson(b));
  // A second team loaded from the same run flies them too.
  CHECK(RolloutReportJson(EvalTeam::FromRun(d + "/run")->Evaluate(c.curriculum.stages.front(), 2, 5,
                                                                  c.eval.intervention)) == RolloutReportJson(a));
  CheckTrainedTeam(d + "/run", "masac", c.curriculum.stages.front(), *team, a);
}

TEST_CASE("TrainFromConfig runs a MAPPO config and EvalTeam flies the policy it wrote", "[train][run][smoke][mappo]") {
  const std::string d = coopnav::test::TempDir("run_mappo_smoke");
  const std::string arena = coopnav::test::TinyConfig(d).curriculum.stages.front();  // writes the tiny arena
  // As coopnav-train reads it: one update per episode, an evaluation and policy.safetensors at episode 2.
  const std::string config = R"({"algorithm": "mappo", "seed": 3, "episodes": 2, "scenarios": [")" + arena + R"("],
    "obs": {"history": 4}, "rl": {"window": 4, "hidden": 16, "critic_hidden": 16, "rollout_episodes": 1, "epochs": 1},
    "eval": {"interval": 2, "episodes": 1}})";
  TrainRunSummary s;
  std::unique_ptr<EvalTeam> team;
  const auto [a, b] = TrainAndEvaluate(config, d + "/run", 2, arena, &s, &team);
  CHECK(s.algorithm == "mappo");
  CHECK(s.episodes == 2);
  CHECK(s.updates == 2);  // one per episode (rollout_episodes 1)
  CHECK(s.mastered.empty());
  CHECK(team->name() == "mappo");
  CHECK_FALSE(team->default_intervention());  // MAPPO is evaluated as trained: without the intervention
  CHECK(a.policy == "mappo");
  CHECK(a.records.size() == 2);
  CHECK(RolloutReportJson(a) == RolloutReportJson(b));
  CheckTrainedTeam(d + "/run", "mappo", arena, *team, a);
}

TEST_CASE("EvalTeam::Scripted flies the scripted baselines and refuses unknown names", "[train][run]") {
  const std::unique_ptr<EvalTeam> greedy = EvalTeam::Scripted("greedy");
  CHECK(greedy->name() == "greedy");
  CHECK(greedy->default_intervention());
  const RolloutReport r = greedy->Evaluate("maze_01", 1, 3, /*intervention=*/true);
  CHECK(r.policy == "greedy");
  CHECK(r.records.size() == 1);
  REQUIRE_THROWS_WITH(EvalTeam::Scripted("masac"), Catch::StartsWith("unknown scripted policy 'masac'"));
}
