#include "train/loop.hpp"

#include <filesystem>

#include "coopnav/core/error.hpp"
#include "train/checkpoint.hpp"
#include "train/recent_outcomes.hpp"

namespace coopnav::detail {

TrainLoop::TrainLoop(const SimConfig& sim, const TaskConfig& task, int max_episode_steps, bool terminate_on_collision,
                     bool eval_intervention, std::string run_dir, int log_window)
    : train_env_(
          [&] {
            SimConfig s = sim;
            s.terminate_on_collision = s.terminate_on_collision || terminate_on_collision;
            s.max_steps = CappedSteps(s.max_steps, max_episode_steps);
            return s;
          }(),
          task),
      eval_env_(sim,
                [&] {
                  TaskConfig t = task;
                  t.intervention.enabled = eval_intervention;
                  return t;
                }()),
      run_(std::move(run_dir)),
      log_window_(log_window) {
  observer_.loop = this;
}

bool TrainLoop::Run(int budget, const std::atomic<bool>* stop, const std::function<bool()>& finished,
                    const std::function<EpisodePick()>& pick, const std::vector<Step>& steps) {
  while (counters.episode < budget && !finished()) {
    const EpisodePick p = pick();
    if (!FlyEpisode(p.scenario, p.tag, /*training=*/true, stop)) return true;
    ++counters.episode;
    learner_->UpdateWhenDue(/*episode_end=*/true);
    for (const Step& step : steps) step(recorder_.episode());
  }
  return false;
}

bool TrainLoop::FlyEpisode(int scenario, int tag, bool training, const std::atomic<bool>* stop) {
  const WorldModel& model = train_env_.model(scenario);
  const int variant = static_cast<int>(episode_rng.UniformInt(static_cast<std::uint64_t>(model.variants().size())));
  const std::uint64_t seed = episode_rng.NextU64();
  const MultiAgentObs& first = Timed(&timing.env, [&]() -> const MultiAgentObs& { return train_env_.Reset(seed, scenario, variant); });
  learner_->BeginEpisode(tag, variant, model.scenario().max_steps, training);
  observer_.training = training;
  // The learner's policy acts from the stream it keeps (MASAC: the warm-up stream).
  const bool finished = RunEpisode(&train_env_, first, &learner_->acting(), learner_->acting_rng(), seed, {}, false,
                                   &recorder_, &observer_, nullptr, stop);
  if (finished) learner_->EndEpisode(train_env_, recorder_.episode().record);
  return finished;
}

void TrainLoop::StepTimer::BeforeStep(const NavEnv& env, const MultiAgentObs& obs) {
  loop->learner_->BeforeStep(env, obs);
  t0 = std::chrono::steady_clock::now();
}

void TrainLoop::StepTimer::AfterStep(const NavEnv& env, const StepResult& step) {
  loop->timing.env += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  loop->learner_->AfterStep(env, step);
  if (!training) return;
  ++loop->counters.env_steps;
  loop->learner_->UpdateWhenDue(/*episode_end=*/false);
}

MetricSummary TrainLoop::Evaluate(Policy* policy, const std::string& scenario, int episodes, std::uint64_t seed) {
  return Timed(&timing.evaluation,
               [&] { return RunRollouts(&eval_env_, eval_env_.ScenarioPool(scenario), policy, episodes, seed).summary; });
}

void TrainLoop::FinalEvaluations(Policy* policy, const std::vector<std::string>& names, int episodes, std::uint64_t seed) {
  for (const auto& name : names) {
    const MetricSummary e = Evaluate(policy, name, episodes, seed);
    LogEvent({{"event", "final_evaluation"}, {"episode", counters.episode}, {"scenario", name}, {"eta", e.eta},
              {"xi", e.xi}, {"terminal_distance", e.terminal_distance}, {"spl", e.spl},
              {"intervention_rate", e.intervention_rate}});
  }
}

void TrainLoop::CreateRun(const std::string& config_json) const {
  run_.Create(config_json, EpisodesCsvHeader(learner_->LogColumns(EpisodeRecord{})));
}

void TrainLoop::TrimLogs(const std::string& dir) const {
  run_.TrimLogs(EpisodesCsvHeader(learner_->LogColumns(EpisodeRecord{})), std::filesystem::path(dir).filename().string(),
                counters.episode, counters.updates);
}

TrainEpisodeLog TrainLoop::LogEpisode(const RolloutEpisode& episode, std::string stage) {
  const EpisodeRecord& r = episode.record;
  TrainEpisodeLog log;
  log.episode = counters.episode;
  log.stage = std::move(stage);
  log.scenario = r.scenario;
  log.variant = r.variant;
  log.steps = r.steps;
  log.team_return = episode.team_return;
  log.all_arrived = r.AllArrived();
  for (int c : r.collisions) log.collisions += c;
  int overridden = 0;
  for (int c : r.intervention_steps) overridden += c;
  log.intervention_rate = AgentStepRate(overridden, static_cast<double>(r.steps * r.num_agents()));
  PushRecent(r, &log.recent_eta, &log.recent_xi);
  log.env_steps = counters.env_steps;
  log.updates = counters.updates;
  log.learner = learner_->LogColumns(r);
  log.seconds = seconds();
  run_.AppendEpisode(log);
  return log;
}

TrainRunSummary TrainLoop::Summary(std::string algorithm, bool interrupted) const {
  TrainRunSummary s;
  s.algorithm = std::move(algorithm);
  s.episodes = counters.episode;
  s.env_steps = counters.env_steps;
  s.updates = counters.updates;
  s.interrupted = interrupted;
  s.seconds = seconds();
  return s;
}

void TrainLoop::PushRecent(const EpisodeRecord& record, double* eta, double* xi) {
  PushRecentOutcome(&recent_, log_window_, record.AllArrived(), record.AnyCollision(), eta, xi);
}

double TrainLoop::seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void TrainLoop::SaveCheckpoint(const Json& extra) {
  std::vector<std::pair<std::string, std::string>> files;
  Json state = extra;
  learner_->AddCheckpoint(&files, &state);
  Json recent = Json::array();
  for (const auto& [a, c] : recent_) recent.push_back({a, c});
  state["episode"] = counters.episode;
  state["env_steps"] = counters.env_steps;
  state["updates"] = counters.updates;
  state["evaluations"] = counters.evaluations;
  state["episode_rng"] = RngJson(episode_rng);
  state["recent"] = recent;
  const std::string name = WriteCheckpoint(run_.dir(), counters.episode, files, state);
  LogEvent({{"event", "checkpoint"}, {"episode", counters.episode}, {"path", name}});
  checkpoint_episode_ = counters.episode;
}

std::pair<std::string, Json> TrainLoop::RestoreCheckpoint(bool ranged) {
  auto checkpoint = ReadLatestCheckpoint(run_.dir());
  const std::string& dir = checkpoint.first;
  const JsonView v(checkpoint.second, dir + "/state.json");
  learner_->RestoreCheckpoint(dir, v);
  auto integer = [&](const char* key, std::int64_t hi) { return ranged ? v[key].IntegerIn(0, hi) : v[key].Integer(); };
  counters.episode = static_cast<int>(integer("episode", INT32_MAX));
  counters.env_steps = integer("env_steps", INT64_MAX);
  counters.updates = integer("updates", INT64_MAX);
  counters.evaluations = static_cast<int>(integer("evaluations", INT32_MAX));
  episode_rng.set_state(RngFromJson(v["episode_rng"]));
  recent_.clear();
  const JsonView recent = v["recent"];
  for (std::size_t k = 0; k < recent.Size(); ++k) recent_.emplace_back(recent[k][0].Bool(), recent[k][1].Bool());
  checkpoint_episode_ = counters.episode;
  return checkpoint;
}

}  // namespace coopnav::detail
