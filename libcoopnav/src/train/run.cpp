#include "coopnav/train/run.hpp"

#include <filesystem>
#include <optional>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/rl/masac.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/train/learned_policy.hpp"
#include "coopnav/train/mappo_trainer.hpp"
#include "coopnav/train/trainer.hpp"
#include "core/json.hpp"
#include "env/scenario_json.hpp"
#include "train/checkpoint.hpp"
#include "train/config_json.hpp"

namespace coopnav {
namespace fs = std::filesystem;

namespace {

// The progress line of either trainer's episode log (MASAC: EpisodeLog, MAPPO: MappoEpisodeLog).
template <typename Log>
TrainProgress ProgressOf(const Log& l, const std::string& stage, int budget, int first_episode, long first_steps) {
  TrainProgress p;
  p.episode = l.episode;
  p.budget = budget;
  p.first_episode = first_episode;
  p.stage = stage;
  p.recent_eta = l.recent_eta;
  p.recent_xi = l.recent_xi;
  p.team_return = l.team_return;
  p.env_steps = l.env_steps;
  p.first_env_steps = first_steps;
  p.updates = l.updates;
  p.seconds = l.seconds;
  return p;
}

// The counters both trainers' summaries have (TrainSummary, MappoTrainSummary).
template <typename Summary>
void CopyCounters(const Summary& s, TrainRunSummary* out) {
  out->episodes = s.episodes;
  out->env_steps = s.env_steps;
  out->updates = s.updates;
  out->interrupted = s.interrupted;
  out->seconds = s.seconds;
}

}  // namespace

namespace detail {
// CheckConfigScenarios of a parsed config.
void CheckConfigScenarios(const JsonView& view, const std::string& algorithm, double uav_radius) {
  const bool mappo = algorithm == "mappo";
  // The lists the file sets, by pointer; what it leaves out keeps the defaults (built-in mazes).
  auto list = [&](const char* section, const char* key) -> std::optional<detail::JsonView> {
    if (section == nullptr) {
      if (view.Has(key)) return view[key];
    } else if (view.Has(section) && view[section].Has(key)) {
      return view[section][key];
    }
    return std::nullopt;
  };
  const auto training = mappo ? list(nullptr, "scenarios") : list("curriculum", "stages");
  int agents = -1;
  std::string first;  // the first training scenario, for messages
  if (!training) {
    const std::string name = mappo ? MappoTrainConfig{}.scenarios.front() : CurriculumConfig{}.stages.front();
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
  if (const auto variety = list("curriculum", "variety"); variety && !mappo) check(*variety, /*pools=*/true);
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
  // The text is parsed once; each reader takes the parsed view.
  const detail::Json root = detail::ParseJsonStrict(text, where);
  const detail::JsonView view(root, where);
  TrainRunSummary out;
  out.algorithm = detail::ConfigAlgorithm(view);
  if (out.algorithm == "mappo") {
    MappoTrainConfig mc;
    detail::ReadTrainConfig(view, &mc);
    detail::CheckConfigScenarios(view, out.algorithm, mc.sim.uav.radius);
    if (options.seed >= 0 && !options.resume) mc.seed = static_cast<std::uint64_t>(options.seed);
    if (options.episodes > 0) mc.episodes = options.episodes;
    MappoTrainer trainer(mc, run_dir);
    if (options.resume) trainer.Resume();
    const int first_episode = trainer.episode();
    const long first_steps = trainer.env_steps();
    const MappoTrainSummary s = trainer.Run(mc.episodes, stop, [&](const MappoEpisodeLog& l) {
      if (on_progress) on_progress(ProgressOf(l, l.scenario, mc.episodes, first_episode, first_steps));
    });
    CopyCounters(s, &out);
    return out;
  }
  TrainConfig config;
  detail::ReadTrainConfig(view, &config);
  detail::CheckConfigScenarios(view, out.algorithm, config.sim.uav.radius);
  if (options.seed >= 0 && !options.resume) config.seed = static_cast<std::uint64_t>(options.seed);
  if (options.episodes > 0) config.episodes = options.episodes;
  Trainer trainer(config, run_dir);
  if (options.resume) trainer.Resume();
  const int first_episode = trainer.episode();
  const long first_steps = trainer.env_steps();
  const TrainSummary s = trainer.Run(config.episodes, stop, [&](const EpisodeLog& l) {
    if (on_progress) on_progress(ProgressOf(l, l.stage, config.episodes, first_episode, first_steps));
  });
  CopyCounters(s, &out);
  out.finished_curriculum = s.finished_curriculum;
  out.mastered = s.mastered;
  return out;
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

std::unique_ptr<EvalTeam> EvalTeam::FromRun(const std::string& path, const std::string& name) {
  std::unique_ptr<EvalTeam> team(new EvalTeam());
  const std::string dir = fs::is_directory(path) ? path : fs::path(path).parent_path().string();
  const std::string config_path = detail::RunDirectory(dir.empty() ? std::string(".") : dir).config();
  if (fs::exists(config_path) && TrainConfigAlgorithm(ReadFile(config_path), config_path) == "mappo") {
    MappoTrainConfig mc;
    team->mappo_ = LoadMappoRun(path, &mc);
    team->name_ = "mappo";
    team->sim_ = mc.sim;
    team->task_ = mc.task;
    team->default_intervention_ = mc.eval.intervention;
    return team;
  }
  TrainConfig config;
  team->masac_ = LoadTrainedLearner(path, &config);
  team->name_ = name;
  team->sim_ = config.sim;
  team->task_ = config.task;
  team->default_intervention_ = config.eval.intervention;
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
  std::unique_ptr<Policy> policy;
  if (masac_) {
    policy = std::make_unique<LearnedPolicy>(masac_.get(), /*deterministic=*/true, name_);
  } else if (mappo_) {
    policy = std::make_unique<MappoPolicy>(mappo_.get(), /*deterministic=*/true);
  } else {
    policy = MakeScriptedPolicy(name_, env.GoalZScale(pool.front()));
  }
  RolloutReport r = RunRollouts(&env, pool, policy.get(), episodes, seed, record_episode, replay);
  r.scenario = scenario;
  return r;
}


}  // namespace coopnav
