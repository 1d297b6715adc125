#include "coopnav/train/run.hpp"

#include <filesystem>
#include <optional>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/train/mappo_trainer.hpp"
#include "core/json.hpp"
#include "env/scenario_json.hpp"
#include "train/algorithms.hpp"
#include "train/run_directory.hpp"
#include "train/config_json.hpp"

namespace coopnav {
namespace fs = std::filesystem;

namespace detail {
// CheckConfigScenarios of a parsed config.
void CheckConfigScenarios(const JsonView& view, const std::string& algorithm, double uav_radius) {
  const Algorithm& a = FindAlgorithm(algorithm);
  // The lists the file sets, by pointer; what it leaves out keeps the defaults (built-in mazes).
  auto list = [&](const char* section, const char* key) -> std::optional<detail::JsonView> {
    if (section == nullptr) {
      if (view.Has(key)) return view[key];
    } else if (view.Has(section) && view[section].Has(key)) {
      return view[section][key];
    }
    return std::nullopt;
  };
  const auto training = list(a.scenarios_section, a.scenarios_key);
  int agents = -1;
  std::string first;  // the first training scenario, for messages
  if (!training) {
    const std::string name = a.default_scenario();
    agents = LoadScenario(name, uav_radius).num_agents();
    first = name + " (the default)";
  }
  auto check = [&](const detail::JsonView& names, bool pools) {
    names.ExpectArray();
    for (std::size_t i = 0; i < names.Size(); ++i) {
      const Scenario s = detail::LoadNamedScenario(names[i], pools, uav_radius);
      if (agents < 0) {
        agents = s.num_agents();
        first = names[i].String() + " (" + names[i].pointer() + ")";
      } else if (s.num_agents() != agents) {
        names[i].Fail("scenario '" + names[i].String() + "' has " + std::to_string(s.num_agents()) +
                      " agents; the first training scenario, " + first + ", has " + std::to_string(agents));
      }
    }
  };
  if (training) check(*training, /*pools=*/false);
  if (const auto variety = list("curriculum", "variety"); variety && a.variety) check(*variety, /*pools=*/true);
  if (const auto final_eval = list("train", "final_eval")) check(*final_eval, /*pools=*/true);
}
}  // namespace detail

void CheckConfigScenarios(const std::string& json_text, const std::string& source, const std::string& algorithm,
                          double uav_radius) {
  const detail::Json root = detail::ParseJsonStrict(json_text, source);
  detail::CheckConfigScenarios(detail::JsonView(root, source), algorithm, uav_radius);
}

TrainRunSummary TrainFromConfig(const std::string& config_json, const std::string& source, const std::string& run_dir,
                                const TrainRunOptions& options, const std::atomic<bool>* stop,
                                const std::function<void(const TrainProgress&)>& on_progress) {
  std::string text = config_json, where = source;
  if (options.resume) {
    // A resumed run keeps the config it was started with (only the budget may grow).
    where = detail::RunDirectory(run_dir).config();
    COOPNAV_THROW_UNLESS(fs::exists(where), run_dir << ": no config.json to resume from");
    text = ReadFile(where);
  }
  // The text is parsed once; the registry's entry reads the parsed view.
  const detail::Json root = detail::ParseJsonStrict(text, where);
  const detail::JsonView view(root, where);
  return detail::AlgorithmOfConfig(view).train(view, run_dir, options, stop, on_progress);
}

#ifndef COOPNAV_DATA_DIR
#define COOPNAV_DATA_DIR "data"
#endif
#ifndef COOPNAV_SOURCE_DATA_DIR
#define COOPNAV_SOURCE_DATA_DIR "data"
#endif

std::string BuiltinPolicyDir() {
  for (const std::string& d : {std::string(COOPNAV_DATA_DIR) + "/policies/builtin",
                              std::string(COOPNAV_SOURCE_DATA_DIR) + "/policies/builtin"}) {
    if (fs::exists(detail::RunDirectory(d).policy())) return d;
  }
  COOPNAV_THROW("--policy builtin: no shipped policy found (data/policies/builtin/policy.safetensors)");
}

EvalTeam::~EvalTeam() = default;

std::unique_ptr<TrainedTeam> TrainedTeam::Load(const std::string& path, const std::string& label) {
  return detail::AlgorithmOfRun(path).load(path, label);
}

std::unique_ptr<EvalTeam> EvalTeam::FromRun(const std::string& path, const std::string& name) {
  return FromTeam(TrainedTeam::Load(path, name));
}

std::unique_ptr<EvalTeam> EvalTeam::FromTeam(std::unique_ptr<TrainedTeam> trained) {
  COOPNAV_THROW_UNLESS(trained != nullptr, "EvalTeam::FromTeam: no team");
  std::unique_ptr<EvalTeam> team(new EvalTeam());
  team->name_ = trained->policy(/*deterministic=*/true).name();
  team->sim_ = trained->sim();
  team->task_ = trained->task();
  team->default_intervention_ = trained->default_intervention();
  team->trained_ = std::move(trained);
  return team;
}

std::unique_ptr<EvalTeam> EvalTeam::Scripted(const std::string& policy, SimConfig sim, TaskConfig task) {
  COOPNAV_THROW_UNLESS(IsScriptedPolicy(policy), "unknown scripted policy '" << policy << "' (expected random or greedy)");
  std::unique_ptr<EvalTeam> team(new EvalTeam());
  team->name_ = policy;
  team->sim_ = std::move(sim);
  team->task_ = std::move(task);
  team->default_intervention_ = true;
  return team;
}

RolloutReport EvalTeam::Evaluate(const std::string& scenario, int episodes, std::uint64_t seed, bool intervention,
                                 int record_episode, std::optional<bool> safety, ReplayRecorder* replay) {
  TaskConfig task = task_;
  task.intervention.enabled = intervention;
  if (safety) task.safety.enabled = *safety;
  NavEnv env(sim_, task);
  const std::vector<int> pool = env.ScenarioPool(scenario);
  // A scripted team's policy depends on the scenario (GreedyPolicy's altitude scale).
  std::unique_ptr<Policy> scripted = trained_ ? nullptr : MakeScriptedPolicy(name_, env.GoalZScale(pool.front()));
  Policy* policy = trained_ ? &trained_->policy(/*deterministic=*/true) : scripted.get();
  RolloutReport r = RunRollouts(&env, pool, policy, episodes, seed, record_episode, replay);
  r.scenario = scenario;
  return r;
}


}  // namespace coopnav
