#include "coopnav/train/mappo_trainer.hpp"

#include <filesystem>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/env/scenario.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/rollout.hpp"
#include "coopnav/train/config.hpp"
#include "core/json.hpp"
#include "train/run_directory.hpp"
#include "train/learners.hpp"

namespace coopnav {
namespace fs = std::filesystem;
using detail::Json;

namespace {

int NumAgents(const std::vector<std::string>& scenarios, double radius) {
  COOPNAV_THROW_UNLESS(!scenarios.empty(), "scenarios: expected at least one scenario");
  const int n = LoadScenario(scenarios.front(), radius).num_agents();
  for (const auto& name : scenarios) {
    COOPNAV_THROW_UNLESS(LoadScenario(name, radius).num_agents() == n,
                         "scenarios: every scenario needs the same number of agents (" << name << ")");
  }
  return n;
}

}  // namespace

TaskConfig MappoDefaultTaskConfig() {
  TaskConfig t;
  t.intervention.enabled = false;
  return t;
}

// ---- trainer ------------------------------------------------------------------------------------

struct MappoTrainer::Impl {
  Impl(const MappoTrainConfig& c, int num_agents, Rng& learner_rng, const std::string& run_dir)
      : loop(c.sim, c.task, c.train.max_episode_steps, /*terminate_on_collision=*/false, c.eval.intervention, run_dir,
             c.train.log_window),
        adapter(c, num_agents, learner_rng, &loop),
        evaluating(&adapter.learner, c.eval.deterministic) {
    loop.set_learner(&adapter);
  }

  detail::TrainLoop loop;
  detail::MappoAdapter adapter;
  MappoPolicy evaluating;
  std::vector<int> scenario_index;  // train_env index of each training scenario
};

MappoTrainer::MappoTrainer(const MappoTrainConfig& config, std::string run_dir)
    : config_(config), run_dir_(std::move(run_dir)) {
  Rng root(config_.seed);
  Rng learner_rng = root.Fork(1);
  impl_ = std::make_unique<Impl>(config_, NumAgents(config_.scenarios, config_.sim.uav.radius), learner_rng, run_dir_);
  impl_->loop.episode_rng = root.Fork(2);
  for (const auto& name : config_.scenarios) {
    impl_->scenario_index.push_back(impl_->loop.train_env().ScenarioIndex(name));
    impl_->loop.eval_env().ScenarioIndex(name);
  }
  // Only now, with every scenario loaded and checked, is anything written.
  impl_->loop.CreateRun(MappoTrainConfigToJson(config_));
}

MappoTrainer::~MappoTrainer() = default;

MappoLearner& MappoTrainer::learner() { return impl_->adapter.learner; }
const TrainCounters& MappoTrainer::counters() const { return impl_->loop.counters; }

MetricSummary MappoTrainer::Evaluate(const std::string& scenario, int episodes, std::uint64_t seed) {
  return impl_->loop.Evaluate(&impl_->evaluating, scenario, episodes, seed);
}

void MappoTrainer::EvaluateScenarios() {
  detail::TrainLoop& loop = impl_->loop;
  const TrainCounters& c = loop.counters;
  ++loop.counters.evaluations;
  for (const auto& name : config_.scenarios) {
    const MetricSummary e = Evaluate(name, config_.eval.episodes, config_.seed * 1000003ULL + static_cast<std::uint64_t>(c.evaluations));
    loop.LogEvent({{"event", "evaluation"}, {"episode", c.episode}, {"env_steps", c.env_steps}, {"scenario", name},
                   {"eta", e.eta}, {"xi", e.xi}, {"terminal_distance", e.terminal_distance}, {"spl", e.spl},
                   {"episode_length", e.episode_length}});
  }
  impl_->adapter.Save(loop.run().policy());
}

TrainRunSummary MappoTrainer::Run(int max_episodes, const std::atomic<bool>* stop,
                                  const std::function<void(const TrainEpisodeLog&)>& on_episode) {
  Impl& m = *impl_;
  const int budget = max_episodes > 0 ? max_episodes : config_.episodes;
  // The side jobs after every training episode, in this order. The stage is the scenario flown.
  const std::vector<detail::TrainLoop::Step> steps = {
      [&](const RolloutEpisode& episode) {
        const TrainEpisodeLog l = m.loop.LogEpisode(episode, episode.record.scenario);
        if (on_episode) on_episode(l);
      },
      [&](const RolloutEpisode&) {
        if (counters().episode % config_.eval.interval == 0) EvaluateScenarios();
      },
      [&](const RolloutEpisode&) {
        if (counters().episode % config_.train.checkpoint_interval == 0) SaveCheckpoint();
      }};
  // A stop cuts the next episode off at its first step (the episode's draw is made first).
  const bool interrupted = m.loop.Run(
      budget, stop, [] { return false; },
      [&] {
        const int k = static_cast<int>(m.loop.episode_rng.UniformInt(m.scenario_index.size()));
        const int scenario = m.scenario_index[static_cast<std::size_t>(k)];
        return detail::EpisodePick{scenario, scenario};
      },
      steps);
  // Before the final evaluation, which advances the acting stream: a resumed run continues from
  // the state an uninterrupted one had here. Not twice for the same state (a budget that is a
  // multiple of train.checkpoint_interval, or a resumed run with nothing left to do).
  if (interrupted || m.loop.checkpoint_episode() != counters().episode) SaveCheckpoint();
  m.adapter.Save(m.loop.run().policy());
  if (!interrupted) {
    m.loop.FinalEvaluations(&m.evaluating, config_.train.final_eval, config_.eval.episodes, config_.seed * 7919ULL + 1);
    // Evaluation advanced the acting stream: the file holds the learner exactly as it ends.
    m.adapter.Save(m.loop.run().policy());
  }
  const TrainRunSummary summary = m.loop.Summary("mappo", interrupted);
  m.loop.LogEnd(summary);
  return summary;
}

void MappoTrainer::SaveCheckpoint() { impl_->loop.SaveCheckpoint(Json::object()); }

void MappoTrainer::Resume() {
  const auto [dir, state] = impl_->loop.RestoreCheckpoint(/*ranged=*/true);
  impl_->loop.TrimLogs(dir);
  impl_->loop.LogEvent({{"event", "resume"}, {"episode", counters().episode}, {"checkpoint", dir}});
}

std::unique_ptr<MappoLearner> LoadMappoRun(const std::string& path, MappoTrainConfig* config_out) {
  std::string dir = path, file;
  if (fs::is_directory(path)) {
    file = detail::RunDirectory(path).policy();
  } else {
    file = path;
    dir = fs::path(path).parent_path().string();
    if (dir.empty()) dir = ".";
  }
  const std::string config_path = detail::RunDirectory(dir).config();
  COOPNAV_THROW_UNLESS(fs::exists(config_path), dir << ": no config.json next to the MAPPO policy");
  COOPNAV_THROW_UNLESS(fs::exists(file), file << ": no MAPPO policy file");
  const MappoTrainConfig config = LoadMappoTrainConfig(config_path);
  Rng rng(config.seed);
  Rng learner_rng = rng.Fork(1);
  auto learner = std::make_unique<MappoLearner>(config.rl, NumAgents(config.scenarios, config.sim.uav.radius), learner_rng);
  learner->Load(file);
  if (config_out) *config_out = config;
  return learner;
}

}  // namespace coopnav
