#include "coopnav/train/trainer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/env/scenario.hpp"
#include "coopnav/rl/masac.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/rollout.hpp"
#include "coopnav/train/learned_policy.hpp"
#include "core/json.hpp"
#include "train/checkpoint.hpp"
#include "train/run_directory.hpp"
#include "train/learners.hpp"

namespace coopnav {
namespace fs = std::filesystem;
using detail::Json;
using detail::kParamTraceHeader;
using detail::ReadLatestCheckpoint;
using detail::RequireFinite;

namespace {

// Stage names of `stages` (indices into `names`), for events.
Json StageNamesJson(const std::vector<std::string>& names, const std::vector<int>& stages) {
  Json out = Json::array();
  for (int s : stages) out.push_back(names[static_cast<std::size_t>(s)]);
  return out;
}

// The re-checked stages of a curriculum event with their eta and xi, for events.
Json StageResultsJson(const std::vector<std::string>& names, const CurriculumEvent& e) {
  Json out = Json::array();
  for (std::size_t k = 0; k < e.retrospective.size(); ++k) {
    out.push_back({{"stage", names[static_cast<std::size_t>(e.retrospective[k])]},
                   {"eta", e.retrospective_results[k].eta},
                   {"xi", e.retrospective_results[k].xi}});
  }
  return out;
}

}  // namespace

namespace {
std::vector<StageThresholds> Thresholds(const CurriculumConfig& c, double radius) {
  std::vector<StageThresholds> t;
  for (const auto& name : c.stages) {
    const Scenario s = LoadScenario(name, radius);
    t.push_back({s.tau_eta, s.tau_xi});
  }
  return t;
}

int NumAgents(const CurriculumConfig& c, double radius) {
  COOPNAV_THROW_UNLESS(!c.stages.empty(), "curriculum.stages: expected at least one stage");
  const int n = LoadScenario(c.stages.front(), radius).num_agents();
  for (const auto& name : c.stages) {
    COOPNAV_THROW_UNLESS(LoadScenario(name, radius).num_agents() == n,
                         "curriculum.stages: every stage needs the same number of agents (" << name << ")");
  }
  return n;
}
}  // namespace

struct Trainer::Impl {
  Impl(const TrainConfig& c, int num_agents, Rng& learner_rng, const std::string& run_dir, const Curriculum* curriculum)
      : loop(c.sim, c.task, c.train.max_episode_steps, c.train.terminate_on_collision, c.eval.intervention, run_dir,
             c.train.log_window),
        adapter(c, num_agents, learner_rng, &loop, [curriculum] { return curriculum->current_stage(); }),
        evaluating(&adapter.learner, c.eval.deterministic) {
    loop.set_learner(&adapter);
  }

  detail::TrainLoop loop;
  detail::MasacAdapter adapter;
  LearnedPolicy evaluating;
  std::vector<ScenarioType> stage_types;              // (stages) the type of each stage
  std::vector<std::pair<ScenarioType, int>> variety;  // curriculum.variety members: (type, train_env index)
};

Trainer::Trainer(const TrainConfig& config, std::string run_dir)
    : config_(config),
      run_dir_(std::move(run_dir)),
      curriculum_(config.curriculum, Thresholds(config.curriculum, config.sim.uav.radius)) {
  Rng root(config_.seed);
  Rng learner_rng = root.Fork(1);
  impl_ = std::make_unique<Impl>(config_, NumAgents(config_.curriculum, config_.sim.uav.radius), learner_rng, run_dir_,
                                 &curriculum_);
  impl_->loop.episode_rng = root.Fork(2);
  impl_->adapter.warmup_rng = root.Fork(3);
  impl_->adapter.sample_rng = root.Fork(4);
  NavEnv& train_env = impl_->loop.train_env();
  for (const auto& name : config_.curriculum.stages) {
    const int index = train_env.ScenarioIndex(name);
    impl_->loop.eval_env().ScenarioIndex(name);
    impl_->stage_types.push_back(train_env.model(index).scenario().type);
  }
  // Training variety after the stages, so stage s stays train_env scenario s.
  for (const auto& pool : config_.curriculum.variety) {
    for (const int index : train_env.ScenarioPool(pool)) {
      const Scenario& s = train_env.model(index).scenario();
      COOPNAV_THROW_UNLESS(s.num_agents() == impl_->adapter.learner.num_agents(),
                           "curriculum.variety: " << s.name << " has " << s.num_agents() << " agents, the stages "
                                                  << impl_->adapter.learner.num_agents());
      impl_->variety.emplace_back(s.type, index);
    }
  }
  // Only now, with every scenario loaded and checked, is anything written.
  impl_->loop.CreateRun(TrainConfigToJson(config_));
}

Trainer::~Trainer() = default;

MasacLearner& Trainer::learner() { return impl_->adapter.learner; }
const TrainCounters& Trainer::counters() const { return impl_->loop.counters; }
const TrainTiming& Trainer::timing() const { return impl_->loop.timing; }
std::uint64_t Trainer::ParameterHash() const { return impl_->adapter.ParameterHash(); }


detail::EpisodePick Trainer::PickEpisode() {
  Impl& m = *impl_;
  const int stage = curriculum_.NextEpisodeStage(m.loop.episode_rng);
  // A variety episode is tagged num_stages() in the replay and demo buffers.
  if (const int v = VarietyScenario(); v >= 0) return {v, curriculum_.num_stages()};
  return {stage, stage};
}

int Trainer::VarietyScenario() {
  Impl& m = *impl_;
  Rng& rng = m.loop.episode_rng;
  const CurriculumConfig& c = config_.curriculum;
  if (m.variety.empty() || c.variety_share <= 0.0) return -1;
  if (rng.Uniform() >= c.variety_share) return -1;
  std::array<bool, 4> reached{};  // by ScenarioType
  for (const int s : curriculum_.mastered()) reached[static_cast<std::size_t>(m.stage_types[s])] = true;
  if (curriculum_.current_stage() >= 0) reached[static_cast<std::size_t>(m.stage_types[curriculum_.current_stage()])] = true;
  std::vector<int> eligible;
  for (const auto& [type, index] : m.variety)
    if (reached[static_cast<std::size_t>(type)]) eligible.push_back(index);
  if (eligible.empty()) return -1;
  return eligible[rng.UniformInt(eligible.size())];
}

StageEvaluation Trainer::EvaluateStage(int stage) {
  const MetricSummary s = Evaluate(config_.curriculum.stages.at(stage), config_.curriculum.eval_episodes,
                                   config_.seed * 1000003ULL + static_cast<std::uint64_t>(++impl_->loop.counters.evaluations));
  return {s.eta, s.xi};
}

MetricSummary Trainer::Evaluate(const std::string& scenario, int episodes, std::uint64_t seed) {
  return impl_->loop.Evaluate(&impl_->evaluating, scenario, episodes, seed);
}

void Trainer::Prefill(const std::vector<int>& stages, const std::atomic<bool>* stop) {
  for (int s : stages) {
    for (int k = 0; k < config_.curriculum.prefill_episodes; ++k) {
      if (stop && stop->load()) return;
      impl_->loop.FlyEpisode(s, s, /*training=*/false, stop);
    }
    impl_->loop.LogEvent(Json({{"event", "prefill"}, {"episode", counters().episode}, {"stage", config_.curriculum.stages[s]},
                   {"episodes", config_.curriculum.prefill_episodes}, {"replay_size", impl_->adapter.replay.size()}})
                 );
  }
}

void Trainer::ApplyLearningRateSchedule() {
  const CurriculumConfig& c = config_.curriculum;
  const double scale = std::max(c.lr_min_scale, std::pow(c.lr_decay, passes_));
  learner().set_learning_rate_scale(static_cast<float>(scale));
}

void Trainer::HandleEvaluation(const std::atomic<bool>* stop) {
  const int episode = counters().episode;
  const int stage = curriculum_.current_stage();
  const StageEvaluation current = EvaluateStage(stage);
  const CurriculumEvent e = curriculum_.OnEvaluation(current, [this](int s) { return EvaluateStage(s); });
  Json j = {{"event", "evaluation"}, {"episode", episode}, {"env_steps", counters().env_steps},
            {"stage", config_.curriculum.stages[stage]}, {"eta", current.eta}, {"xi", current.xi}, {"passed", e.passed}};
  if (e.passed) {
    j["retrospective"] = StageResultsJson(config_.curriculum.stages, e);
    j["reinstated"] = StageNamesJson(config_.curriculum.stages, e.reinstated);
    j["next_stage"] = e.next_stage >= 0 ? Json(config_.curriculum.stages[e.next_stage]) : Json(nullptr);
    if (config_.train.keep_pass_policies) {
      // Before the learning-rate change: the saved optimiser state is the one that passed.
      // A stage given as a file path is named by its stem.
      const std::string stem = fs::path(config_.curriculum.stages[stage]).stem().string();
      const std::string name = "passes/" + stem + "-episode-" + std::to_string(episode) + ".safetensors";
      RequireFinite(learner().StateTensors(), run_dir_, "save the policy of the pass at", episode);
      fs::create_directories(run_dir_ + "/passes");
      learner().Save(run_dir_ + "/" + name);
      j["policy"] = name;
    }
    ++passes_;
    ApplyLearningRateSchedule();
    j["lr_scale"] = learner().learning_rate_scale();
  }
  impl_->loop.LogEvent(j);
  if (e.passed && !curriculum_.finished()) Prefill(e.prefill, stop);
}

TrainRunSummary Trainer::Run(int max_episodes, const std::atomic<bool>* stop,
                             const std::function<void(const TrainEpisodeLog&)>& on_episode) {
  Impl& m = *impl_;
  const int budget = max_episodes > 0 ? max_episodes : config_.episodes;
  // The side jobs after every training episode, in this order.
  const std::vector<detail::TrainLoop::Step> steps = {
      [&](const RolloutEpisode& episode) {
        const TrainEpisodeLog l = m.loop.LogEpisode(episode, config_.curriculum.stages[curriculum_.current_stage()]);
        if (on_episode) on_episode(l);
      },
      [&](const RolloutEpisode&) {
        if (counters().episode % config_.curriculum.eval_interval == 0) HandleEvaluation(stop);
      },
      [&](const RolloutEpisode&) {
        if (counters().episode % config_.train.checkpoint_interval == 0) SaveCheckpoint();
      }};
  // A stop between episodes ends the run before the next pick.
  const bool cut_off = m.loop.Run(
      budget, stop, [&] { return curriculum_.finished() || (stop && stop->load()); }, [&] { return PickEpisode(); },
      steps);
  // A stop that cut an episode off or came before the budget (or the curriculum) ran out; one
  // raised as the last episode ended does not undo a finished run.
  const bool interrupted =
      cut_off || (stop && stop->load() && counters().episode < budget && !curriculum_.finished());
  SaveCheckpoint();
  m.adapter.Save(impl_->loop.run().policy());
  // Zero-shot evaluation on held-out scenarios (e.g. maze_mix), after training.
  if (!interrupted)
    m.loop.FinalEvaluations(&m.evaluating, config_.train.final_eval, config_.curriculum.eval_episodes,
                            config_.seed * 7919ULL + 1);
  TrainRunSummary summary = m.loop.Summary("masac", interrupted);
  summary.curriculum = true;
  summary.finished_curriculum = curriculum_.finished();
  for (int s : curriculum_.mastered()) summary.mastered.push_back(config_.curriculum.stages[s]);
  m.loop.LogEnd(summary);
  return summary;
}

void Trainer::SaveCheckpoint() {
  impl_->loop.SaveCheckpoint({{"passes", passes_}, {"mastered", curriculum_.mastered()}, {"queue", curriculum_.queue()}});
}

void Trainer::Resume() {
  const auto [dir, state] = impl_->loop.RestoreCheckpoint(/*ranged=*/false);
  const detail::JsonView v(state, dir + "/state.json");
  // Checkpoints written before the learning-rate schedule existed have no "passes".
  passes_ = state.contains("passes") ? static_cast<int>(v["passes"].Integer()) : 0;
  ApplyLearningRateSchedule();
  auto ints = [&](const char* key) {
    std::vector<int> out;
    const detail::JsonView a = v[key];
    for (std::size_t k = 0; k < a.Size(); ++k) out.push_back(static_cast<int>(a[k].Integer()));
    return out;
  };
  curriculum_.Restore(ints("mastered"), ints("queue"));
  impl_->loop.TrimLogs(dir);
  const detail::RunDirectory run(run_dir_);
  if (fs::exists(run.param_trace())) detail::KeepLogRowsUpTo(run.param_trace(), kParamTraceHeader, counters().updates);
  impl_->loop.LogEvent(Json({{"event", "resume"}, {"episode", counters().episode}, {"checkpoint", dir}}));
  // Startup evaluation (Algorithm 1): mastered stages are re-checked and prefilled.
  const CurriculumEvent e = curriculum_.StartupEvaluation([this](int s) { return EvaluateStage(s); });
  impl_->loop.LogEvent(Json({{"event", "startup_evaluation"}, {"episode", counters().episode}, {"results", StageResultsJson(config_.curriculum.stages, e)},
                 {"reinstated", StageNamesJson(config_.curriculum.stages, e.reinstated)}})
               );
  Prefill(e.prefill, nullptr);
}

std::unique_ptr<MasacLearner> LoadTrainedLearner(const std::string& path, TrainConfig* config_out) {
  std::string dir = path, weights;
  if (fs::is_directory(path)) {
    const detail::RunDirectory run(path);
    weights = run.policy();
    if (!fs::exists(weights) && fs::exists(run.latest())) weights = ReadLatestCheckpoint(path).first + "/learner.safetensors";
  } else {
    weights = path;
    dir = fs::path(path).parent_path().string();
    if (dir.empty()) dir = ".";
    // A checkpoint's config lives one level up, in the run directory.
    if (!fs::exists(detail::RunDirectory(dir).config()) && fs::exists(detail::RunDirectory(dir + "/..").config())) dir += "/..";
  }
  COOPNAV_THROW_UNLESS(fs::exists(weights), weights << ": no trained policy here");
  const std::string config_path = detail::RunDirectory(dir).config();
  COOPNAV_THROW_UNLESS(fs::exists(config_path), config_path << ": missing (a policy needs the config it was trained with)");
  const TrainConfig config = LoadTrainConfig(config_path);
  Rng rng(config.seed);
  const int n = NumAgents(config.curriculum, config.sim.uav.radius);
  auto learner = std::make_unique<MasacLearner>(config.rl, n, rng, ObservationLayout(config.task.obs));
  learner->Load(weights);
  if (config_out) *config_out = config;
  return learner;
}

}  // namespace coopnav
