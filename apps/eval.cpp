// coopnav-eval (--run RUN_DIR | --checkpoint FILE | --policy builtin|greedy|random|follower)
//              --scenario NAME_OR_FILE --episodes N --seed N [--json OUT.json] [--svg OUT.svg]
//              [--replay OUT.html] [--intervention on|off] [--safety on|off] [--sim FILE] [--task FILE]
// Evaluates a team over the scenario's pair variants (round-robin) with the metrics of S12.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/env/scenario.hpp"
#include "coopnav/task/policy.hpp"
#include "coopnav/task/replay.hpp"
#include "coopnav/task/rollout.hpp"
#include "coopnav/train/run.hpp"

int main(int argc, char** argv) {
  CLI::App app{"coopnav-eval: evaluate a trained or scripted team"};
  std::string run, checkpoint, policy_name, scenario, json_path, svg_path, replay_path, intervention, safety, sim_patch, task_patch;
  int episodes = 20;
  std::uint64_t seed = 0;
  auto* g = app.add_option_group("policy");
  g->add_option("--run", run, "a run directory of coopnav-train");
  g->add_option("--checkpoint", checkpoint, "a learner/policy .safetensors file (config.json beside it)");
  std::vector<std::string> policies = {"builtin"};  // the shipped team, then the scripted policies
  for (const std::string& name : coopnav::ScriptedPolicyNames()) policies.push_back(name);
  std::string policy_help;
  for (const std::string& name : policies) policy_help += (policy_help.empty() ? "" : " | ") + name;
  g->add_option("--policy", policy_name, policy_help)->check(CLI::IsMember(policies));
  g->require_option(1);
  app.add_option("--scenario", scenario, "built-in name, JSON path, generated:<type>:<seed> or a pool generated:<type>:<a>-<b>")->required();
  app.add_option("--episodes", episodes, "episodes (pair variants round-robin)")->check(CLI::Range(1, 1000000));
  app.add_option("--seed", seed, "base seed");
  app.add_option("--json", json_path, "write the metrics as one JSON object");
  app.add_option("--svg", svg_path, "draw the first episode's trajectories (top view and height profile)");
  app.add_option("--replay", replay_path, "write every episode as one self-contained HTML replay page (docs/replay.md)");
  app.add_option("--intervention", intervention, "local-optima intervention on|off (default: the run's eval.intervention: on for the full framework, off for MAPPO and the ablations without it; on for scripted policies)")
      ->check(CLI::IsMember({"on", "off"}));
  app.add_option("--safety", safety, "execution-level safety filter on|off (default: the run's safety.enabled; off for scripted policies)")
      ->check(CLI::IsMember({"on", "off"}));
  app.add_option("--sim", sim_patch, "simulator fields to change, as a JSON object over the team's own \"sim\" section (e.g. data/configs/eval/noise_on.json, noise_off.json)");
  app.add_option("--task", task_patch, "intervention/safety/reward fields to change, as a JSON object over the team's own task sections ({\"intervention\": {...}, \"safety\": {...}}); --intervention and --safety still apply");
  CLI11_PARSE(app, argc, argv);
  try {
    std::unique_ptr<coopnav::EvalTeam> team =
        !run.empty()              ? coopnav::EvalTeam::FromRun(run)
        : !checkpoint.empty()     ? coopnav::EvalTeam::FromRun(checkpoint)
        : policy_name == "builtin" ? coopnav::EvalTeam::FromRun(coopnav::BuiltinPolicyDir(), "builtin")
                                   : coopnav::EvalTeam::Scripted(policy_name);
    if (!sim_patch.empty()) team->set_sim(coopnav::PatchSimConfig(team->sim(), coopnav::ReadFile(sim_patch), sim_patch));
    if (!task_patch.empty()) {
      const coopnav::TaskConfig task = coopnav::PatchTaskConfig(team->task(), coopnav::ReadFile(task_patch), task_patch);
      coopnav::TaskConfig same_obs = task;
      same_obs.obs = team->task().obs;
      COOPNAV_THROW_UNLESS(coopnav::TaskConfigToJson(same_obs) == coopnav::TaskConfigToJson(task),
                           task_patch << ": /obs: the observation is the one the policy was trained on and cannot change");
      team->set_task(task);
    }
    const bool with_intervention = intervention.empty() ? team->default_intervention() : intervention == "on";
    std::optional<bool> with_safety;
    if (!safety.empty()) with_safety = safety == "on";
    std::optional<coopnav::ReplayRecorder> replay;
    if (!replay_path.empty()) replay.emplace();
    const coopnav::RolloutReport r = team->Evaluate(scenario, episodes, seed, with_intervention, svg_path.empty() ? -1 : 0,
                                                    with_safety, replay ? &*replay : nullptr);
    const coopnav::MetricSummary& s = r.summary;
    // As the JSON's null: no episode had every agent arrive, so there is no gap to report.
    std::ostringstream gap;
    gap << std::fixed << std::setprecision(3);
    if (s.arrival_gap_episodes > 0) gap << s.arrival_gap << " steps"; else gap << "none (no episode all arrived)";
    std::cout << std::fixed << std::setprecision(3) << r.scenario << " policy=" << r.policy << " episodes=" << s.episodes
              << "\n  eta " << s.eta << " [" << s.eta_ci.lo << ", " << s.eta_ci.hi << "]  xi " << s.xi << " [" << s.xi_ci.lo
              << ", " << s.xi_ci.hi << "]  terminal_distance " << s.terminal_distance << " m  arrival_gap " << gap.str()
              << "  spl " << s.spl << "  intervention_rate " << s.intervention_rate << "\n  collision episodes by type: static "
              << s.xi_by_type[0] << "  agent " << s.xi_by_type[1] << "  dynamic " << s.xi_by_type[2]
              << "  (events while overridden: " << s.overridden_collision_share << ")\n";
    if (r.safety)
      std::cout << "  safety filter: corrected " << s.safety_rate << " of agent-steps, mean correction "
                << s.safety_correction << "\n";
    // Ours beyond S12 (docs/task.md, "Metrics").
    std::cout << "  sct " << s.sct << " [" << s.sct_ci.lo << ", " << s.sct_ci.hi << "]  makespan ";
    if (s.arrival_gap_episodes > 0) std::cout << s.makespan << " steps"; else std::cout << "none";
    std::cout << "\n  agent-steps flown by:";
    for (int k = 0; k < coopnav::kNumFlown; ++k)
      std::cout << " " << coopnav::FlownName(static_cast<coopnav::Flown>(k)) << " " << s.flown_share[k];
    std::cout << "\n  outcomes:";
    for (int k = 0; k < coopnav::kNumOutcomes; ++k)
      std::cout << " " << coopnav::OutcomeName(static_cast<coopnav::EpisodeOutcome>(k)) << " " << s.outcome_rate[k];
    std::cout << "  (a deadlock flagged in " << s.deadlock_rate << " of the episodes)\n";
    if (!json_path.empty()) coopnav::WriteFileAtomic(json_path, coopnav::RolloutReportJson(r));
    if (!svg_path.empty()) {
      const auto& ep = r.records.front();
      const std::string title = r.scenario + " " + ep.record.variant + " " + r.policy +
                                (ep.record.AllArrived() ? " (all arrived)" : " (not all arrived)");
      coopnav::WriteFileAtomic(svg_path, coopnav::RolloutTrajectorySvg(coopnav::LoadScenario(coopnav::ExpandScenarioPool(scenario).front(), team->sim().uav.radius), ep, title));
    }
    if (replay)
      coopnav::WriteReplayPage(replay_path, replay->replay(), coopnav::ReplayTitle(r, seed));
  } catch (const std::exception& e) {
    std::cerr << "coopnav-eval: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
