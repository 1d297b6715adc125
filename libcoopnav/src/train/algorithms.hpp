// The one registry from a training config's "algorithm" name to its implementation: how it
// trains (TrainFromConfig), which lists of its config name training scenarios
// (CheckConfigScenarios) and how its trained team is loaded for evaluation (EvalTeam). What to
// run is chosen by name here only; elsewhere a config's reader or a checkpoint checks that the
// name is its own, and each trainer names its summary.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "coopnav/env/config.hpp"
#include "coopnav/task/config.hpp"
#include "coopnav/task/policy.hpp"
#include "coopnav/train/run.hpp"
#include "core/json.hpp"

namespace coopnav::detail {

struct Algorithm {
  const char* name;  // the config's "algorithm"
  // Where its configs list the training scenarios ({section, key}; section null: top level),
  // the default when they do not, and whether curriculum.variety pools apply.
  const char* scenarios_section;
  const char* scenarios_key;
  std::string (*default_scenario)();
  bool variety;
  // Reads its config from the parsed `view` (throws at the first bad field), for a check.
  void (*check_config)(const JsonView& view);
  // Reads its config from the parsed `view`, applies the options and trains into `run_dir`.
  TrainRunSummary (*train)(const JsonView& view, const std::string& run_dir, const TrainRunOptions& options,
                           const std::atomic<bool>* stop, const std::function<void(const TrainProgress&)>& on_progress);
  // The team of a run directory or policy file (TrainedTeam::Load); `label` names a MASAC
  // policy ("masac", "builtin").
  std::unique_ptr<TrainedTeam> (*load)(const std::string& path, const std::string& label);
};

// CheckConfigScenarios (coopnav/train/run.hpp) of a parsed config.
void CheckConfigScenarios(const JsonView& view, const std::string& algorithm, double uav_radius);

// Every algorithm, MASAC (the default of a config without "algorithm") first.
const std::vector<Algorithm>& Algorithms();
// The algorithm called `name`; throws naming the known ones.
const Algorithm& FindAlgorithm(const std::string& name);
// The algorithm a parsed training config names in "algorithm" (the default when absent); fails
// at /algorithm naming the known ones.
const Algorithm& AlgorithmOfConfig(const JsonView& view);
// The algorithm of the run at `path` (a run directory, or a file in one): its config.json's
// "algorithm"; MASAC when there is no config.json (its loader names what is missing).
const Algorithm& AlgorithmOfRun(const std::string& path);

}  // namespace coopnav::detail
