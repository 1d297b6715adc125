// coopnav-eval (--run RUN_DIR | --checkpoint FILE | --policy builtin|greedy|random)
//              --scenario NAME_OR_FILE --episodes N --seed N [--json OUT.json] [--svg OUT.svg]
//              [--intervention on|off]
// Evaluates a team over the scenario's pair variants (round-robin) with the metrics of S12.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/rl/masac.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/rollout.hpp"
#include "coopnav/train/learned_policy.hpp"
#include "coopnav/train/mappo_trainer.hpp"
#include "coopnav/train/trainer.hpp"

#ifndef COOPNAV_DATA_DIR
#define COOPNAV_DATA_DIR "data"
#endif
#ifndef COOPNAV_SOURCE_DATA_DIR
#define COOPNAV_SOURCE_DATA_DIR "data"
#endif

namespace {

nlohmann::json IntervalJson(const coopnav::Interval& i) { return {i.lo, i.hi}; }

std::string BuiltinPolicyDir() {
  // The shipped policy (data/policies/builtin): installed, or in the source tree this was built from.
  for (const std::string& d : {std::string(COOPNAV_DATA_DIR) + "/policies/builtin",
                              std::string(COOPNAV_SOURCE_DATA_DIR) + "/policies/builtin"}) {
    if (std::filesystem::exists(d + "/policy.safetensors")) return d;
  }
  COOPNAV_THROW("--policy builtin: no shipped policy found (data/policies/builtin/policy.safetensors)");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"coopnav-eval: evaluate a trained or scripted team"};
  std::string run, checkpoint, policy_name, scenario, json_path, svg_path, intervention;
  int episodes = 20;
  std::uint64_t seed = 0;
  auto* g = app.add_option_group("policy");
  g->add_option("--run", run, "a run directory of coopnav-train");
  g->add_option("--checkpoint", checkpoint, "a learner/policy .safetensors file (config.json beside it)");
  g->add_option("--policy", policy_name, "builtin | greedy | random")->check(CLI::IsMember({"builtin", "greedy", "random"}));
  g->require_option(1);
  app.add_option("--scenario", scenario, "built-in name or JSON path")->required();
  app.add_option("--episodes", episodes, "episodes (pair variants round-robin)")->check(CLI::Range(1, 1000000));
  app.add_option("--seed", seed, "base seed");
  app.add_option("--json", json_path, "write the metrics as one JSON object");
  app.add_option("--svg", svg_path, "draw the first episode's trajectories (top view and height profile)");
  app.add_option("--intervention", intervention, "local-optima intervention on|off (default: on, part of the deployed system; off for MAPPO, which trains without it)")
      ->check(CLI::IsMember({"on", "off"}));
  CLI11_PARSE(app, argc, argv);
  try {
    coopnav::TrainConfig config;
    std::unique_ptr<coopnav::MasacLearner> learner;
    std::unique_ptr<coopnav::Policy> policy;
    std::unique_ptr<coopnav::MappoLearner> mappo;
    const std::string learned = !run.empty() ? run : checkpoint;
    const std::string learned_dir = learned.empty()                          ? ""
                                    : std::filesystem::is_directory(learned) ? learned
                                                                             : std::filesystem::path(learned).parent_path().string();
    const std::string learned_cfg = learned_dir.empty() ? "" : learned_dir + "/config.json";
    if (!learned_cfg.empty() && std::filesystem::exists(learned_cfg) &&
        coopnav::TrainConfigAlgorithm(coopnav::ReadFile(learned_cfg), learned_cfg) == "mappo") {
      coopnav::MappoTrainConfig mc;
      mappo = coopnav::LoadMappoRun(learned, &mc);
      config.sim = mc.sim;
      config.task = mc.task;
      policy = std::make_unique<coopnav::MappoPolicy>(mappo.get(), /*deterministic=*/true);
    } else if (!run.empty() || !checkpoint.empty() || policy_name == "builtin") {
      const std::string path = !run.empty() ? run : !checkpoint.empty() ? checkpoint : BuiltinPolicyDir();
      learner = coopnav::LoadTrainedLearner(path, &config);
      policy = std::make_unique<coopnav::LearnedPolicy>(learner.get(), /*deterministic=*/true,
                                                        policy_name == "builtin" ? "builtin" : "masac");
    }
    coopnav::TaskConfig task = config.task;
    task.intervention.enabled = intervention.empty() ? !mappo : intervention == "on";
    coopnav::NavEnv env(config.sim, task);
    const int index = env.ScenarioIndex(scenario);
    if (!policy) policy = coopnav::MakeScriptedPolicy(policy_name, env.model(index).scenario().diagonal());
    const coopnav::RolloutReport r = coopnav::RunRollouts(&env, index, policy.get(), episodes, seed, svg_path.empty() ? -1 : 0);
    const coopnav::MetricSummary& s = r.summary;
    std::cout << std::fixed << std::setprecision(3) << r.scenario << " policy=" << policy->name() << " episodes=" << s.episodes
              << "\n  eta " << s.eta << " [" << s.eta_ci.lo << ", " << s.eta_ci.hi << "]  xi " << s.xi << " [" << s.xi_ci.lo
              << ", " << s.xi_ci.hi << "]  terminal_distance " << s.terminal_distance << " m  arrival_gap " << s.arrival_gap
              << " steps  spl " << s.spl << "  intervention_rate " << s.intervention_rate << "\n  collision episodes by type: static "
              << s.xi_by_type[0] << "  agent " << s.xi_by_type[1] << "  dynamic " << s.xi_by_type[2]
              << "  (events while overridden: " << s.overridden_collision_share << ")\n";
    if (!json_path.empty()) {
      nlohmann::json j;
      j["scenario"] = r.scenario;
      j["policy"] = policy->name();
      j["episodes"] = s.episodes;
      j["eta"] = s.eta;
      j["xi"] = s.xi;
      j["terminal_distance"] = s.terminal_distance;
      j["arrival_gap"] = s.arrival_gap_episodes > 0 ? nlohmann::json(s.arrival_gap) : nlohmann::json(nullptr);
      j["spl"] = s.spl;
      j["intervention_rate"] = s.intervention_rate;
      j["episode_length"] = s.episode_length;
      j["xi_by_type"] = {{"static", s.xi_by_type[0]}, {"agent", s.xi_by_type[1]}, {"dynamic", s.xi_by_type[2]}};
      j["overridden_collision_share"] = s.overridden_collision_share;
      j["gate_weights"] = s.mean_gate_weights;
      j["per_agent"] = s.per_agent_success;
      j["ci"] = {{"eta", IntervalJson(s.eta_ci)},
                 {"xi", IntervalJson(s.xi_ci)},
                 {"terminal_distance", IntervalJson(s.terminal_distance_ci)},
                 {"arrival_gap", IntervalJson(s.arrival_gap_ci)},
                 {"spl", IntervalJson(s.spl_ci)}};
      coopnav::WriteFileAtomic(json_path, j.dump(2) + "\n");
    }
    if (!svg_path.empty()) {
      const auto& ep = r.records.front();
      const std::string title = r.scenario + " " + ep.record.variant + " " + policy->name() +
                                (ep.record.AllArrived() ? " (all arrived)" : " (not all arrived)");
      coopnav::WriteFileAtomic(svg_path, coopnav::RolloutTrajectorySvg(env.model(index).scenario(), ep, title));
    }
  } catch (const std::exception& e) {
    std::cerr << "coopnav-eval: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
