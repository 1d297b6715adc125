// The `rollout` subcommand of coopnav-inspect (S13):
//   coopnav-inspect rollout SCENARIO --policy greedy|random|follower [--intervention on|off]
//                   [--safety on|off] [--task FILE] [--sim FILE] [--episodes N] [--seed N] [--json FILE] [--svg FILE]
//                   [--replay FILE]
// Prints eta, xi, mean terminal distance, arrival gap and intervention rate; --json writes them
// as one object (keys eta, xi, terminal_distance, arrival_gap, intervention_rate, episodes);
// --svg draws the trajectories of the first episode; --replay writes every episode as one HTML
// replay page (docs/replay.md). Call AddRolloutCommand(app) before parsing;
// the callback runs the rollouts; an error prints one line and exits 1 through CLI11.
#pragma once

#include <cmath>

#include <CLI/CLI.hpp>
#include <cstdint>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "coopnav/core/io.hpp"
#include "coopnav/task/policy.hpp"
#include "coopnav/task/replay.hpp"
#include "coopnav/task/rollout.hpp"

namespace coopnav_apps {

struct RolloutArgs {
  std::string scenario;
  std::string policy = "greedy";
  std::string intervention = "on";
  std::string safety = "off";
  std::string task;  // task config JSON (obs, reward, intervention, safety sections)
  std::string sim;   // simulator config JSON
  int episodes = 20;
  std::uint64_t seed = 0;
  std::string json;
  std::string svg;
  std::string replay;
};

inline void RunRolloutCommand(const RolloutArgs& a) {
  coopnav::RolloutOptions options;
  options.scenario = a.scenario;
  options.policy = a.policy;
  if (!a.task.empty()) options.task = coopnav::LoadTaskConfig(a.task);
  if (!a.sim.empty()) options.sim = coopnav::PatchSimConfig(options.sim, coopnav::ReadFile(a.sim), a.sim);
  options.intervention = a.intervention == "on";
  options.task.safety.enabled = a.safety == "on";
  options.episodes = a.episodes;
  options.seed = a.seed;
  options.record_episode = a.svg.empty() ? -1 : 0;
  std::optional<coopnav::ReplayRecorder> replay;
  if (!a.replay.empty()) replay.emplace();
  const coopnav::RolloutReport r = coopnav::RunRollouts(options, replay ? &*replay : nullptr);
  const coopnav::MetricSummary& s = r.summary;
  std::cout << std::fixed << std::setprecision(3) << r.scenario << " policy=" << r.policy
            << " intervention=" << (r.intervention ? "on" : "off") << " safety=" << (r.safety ? "on" : "off")
            << " episodes=" << s.episodes << "\n"
            << "  eta " << s.eta << "  xi " << s.xi << "  terminal_distance " << s.terminal_distance << " m"
            << "  arrival_gap ";
  // As the JSON's null when no episode had every agent arrive.
  if (s.arrival_gap_episodes == 0) std::cout << "none (no episode all arrived)"; else std::cout << s.arrival_gap << " steps";
  std::cout << "  intervention_rate " << s.intervention_rate << "\n";
  if (r.safety)
    std::cout << "  safety filter: corrected " << s.safety_rate << " of agent-steps, mean correction "
              << s.safety_correction << "\n";
  if (!a.json.empty()) coopnav::WriteFileAtomic(a.json, coopnav::RolloutReportJson(r));
  if (!a.svg.empty()) {
    const coopnav::Scenario s = coopnav::LoadScenario(coopnav::ExpandScenarioPool(a.scenario).front());
    const auto& ep = r.records.front();
    const coopnav::EpisodeRecord& rec = ep.record;
    const std::string title = s.name + " " + rec.variant + " " + r.policy + (r.intervention ? " + intervention" : "") +
                              (rec.AllArrived() ? " (all arrived)" : " (not all arrived)");
    coopnav::WriteFileAtomic(a.svg, coopnav::RolloutTrajectorySvg(s, ep, title));
  }
  if (replay)
    coopnav::WriteReplayPage(a.replay, replay->replay(), coopnav::ReplayTitle(r, a.seed));
}

// Registers `rollout` on `app`. The returned subcommand runs when selected.
inline CLI::App* AddRolloutCommand(CLI::App& app) {
  auto args = std::make_shared<RolloutArgs>();
  CLI::App* cmd = app.add_subcommand("rollout", "run a scripted policy over the pair variants and report metrics");
  cmd->add_option("scenario", args->scenario, "built-in name, JSON path, generated:<type>:<seed> or a pool generated:<type>:<a>-<b>")->required();
  std::string policy_help;
  for (const std::string& name : coopnav::ScriptedPolicyNames()) policy_help += (policy_help.empty() ? "" : " | ") + name;
  cmd->add_option("--policy", args->policy, policy_help)->check(CLI::IsMember(coopnav::ScriptedPolicyNames()));
  cmd->add_option("--intervention", args->intervention, "local-optima intervention on|off")
      ->check(CLI::IsMember({"on", "off"}));
  cmd->add_option("--safety", args->safety, "execution-level safety filter on|off (default off)")
      ->check(CLI::IsMember({"on", "off"}));
  cmd->add_option("--task", args->task, "task config JSON (obs, reward, intervention, safety; --intervention and --safety still apply)");
  cmd->add_option("--sim", args->sim, "simulator config JSON (the \"sim\" section of a training config)");
  cmd->add_option("--episodes", args->episodes, "number of episodes")->check(CLI::Range(1, 1000000));
  cmd->add_option("--seed", args->seed, "base seed");
  cmd->add_option("--json", args->json, "write the metrics as one JSON object");
  cmd->add_option("--svg", args->svg, "draw the trajectories of the first episode");
  cmd->add_option("--replay", args->replay, "write every episode as one self-contained HTML replay page (docs/replay.md)");
  cmd->callback([args]() {
    try {
      RunRolloutCommand(*args);
    } catch (const std::exception& e) {
      // One line on stderr; CLI11 turns RuntimeError into the exit code without a message.
      std::cerr << "coopnav-inspect rollout: " << e.what() << "\n";
      throw CLI::RuntimeError(1);
    }
  });
  return cmd;
}

}  // namespace coopnav_apps
