#include "coopnav/train/mappo_trainer.hpp"

#include <chrono>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/env/scenario.hpp"
#include "coopnav/obs/layout.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/rollout.hpp"
#include "coopnav/train/config.hpp"
#include "core/json.hpp"
#include "train/checkpoint.hpp"
#include "train/recent_outcomes.hpp"

namespace coopnav {
namespace fs = std::filesystem;
using detail::Json;
using detail::JsonView;

namespace {

// The MASAC trainer's columns where they mean the same; critic_loss / actor_loss are MAPPO's
// value and surrogate losses, and the MASAC-only columns give way to PPO diagnostics.
constexpr const char* kMappoCsvHeader =
    "episode,stage,scenario,variant,steps,team_return,all_arrived,collisions,intervention_rate,recent_eta,recent_xi,"
    "env_steps,updates,critic_loss,actor_loss,entropy,approx_kl,clip_fraction,explained_variance,log_std,seconds";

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
  Impl(const MappoTrainConfig& c, int num_agents, Rng& root)
      : learner(c.rl, num_agents, root),
        buffer(num_agents, 4096),
        train_env(
            [&] {
              SimConfig s = c.sim;
              s.max_steps = CappedSteps(s.max_steps, c.train.max_episode_steps);
              return s;
            }(),
            c.task),
        eval_env(c.sim, [&] {
          TaskConfig t = c.task;
          t.intervention.enabled = c.eval.intervention;
          return t;
        }()),
        evaluating(&learner, c.eval.deterministic) {}

  MappoLearner learner;
  MappoRolloutBuffer buffer;
  NavEnv train_env;
  NavEnv eval_env;
  MappoPolicy evaluating;
  std::vector<int> scenario_index;  // train_env index of each training scenario
  Rng episode_rng{0};               // scenario, variant and seed of each episode
  int episodes_in_buffer = 0;
  long updates = 0;
  int nonfinite = 0;
  MappoUpdateStats last;
  std::deque<std::pair<bool, bool>> recent;
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
};

MappoTrainer::MappoTrainer(const MappoTrainConfig& config, std::string run_dir)
    : config_(config), run_dir_(std::move(run_dir)) {
  Rng root(config_.seed);
  Rng learner_rng = root.Fork(1);
  impl_ = std::make_unique<Impl>(config_, NumAgents(config_.scenarios, config_.sim.uav.radius), learner_rng);
  impl_->episode_rng = root.Fork(2);
  for (const auto& name : config_.scenarios) {
    impl_->scenario_index.push_back(impl_->train_env.ScenarioIndex(name));
    impl_->eval_env.ScenarioIndex(name);
  }
  // Only now, with every scenario loaded and checked, is anything written.
  detail::RunDirectory(run_dir_).Create(MappoTrainConfigToJson(config_), kMappoCsvHeader);
}

MappoTrainer::~MappoTrainer() = default;

MappoLearner& MappoTrainer::learner() { return impl_->learner; }

long MappoTrainer::updates() const { return impl_->updates; }

void MappoTrainer::LogEvent(const std::string& json_line) { detail::RunDirectory(run_dir_).AppendEvent(json_line); }

MetricSummary MappoTrainer::Evaluate(const std::string& scenario, int episodes, std::uint64_t seed) {
  NavEnv& env = impl_->eval_env;
  return RunRollouts(&env, env.ScenarioPool(scenario), &impl_->evaluating, episodes, seed).summary;
}

MappoTrainSummary MappoTrainer::Run(int max_episodes, const std::atomic<bool>* stop,
                                    const std::function<void(const MappoEpisodeLog&)>& on_episode) {
  Impl& m = *impl_;
  const int budget = max_episodes > 0 ? max_episodes : config_.episodes;
  MappoTrainSummary summary;
  NavEnv& env = m.train_env;
  const int n = m.learner.num_agents();
  RlMatrix obs_now(n, kObsDim), obs_next(n, kObsDim), action, raw, log_prob;
  std::vector<char> active(static_cast<std::size_t>(n));
  Eigen::MatrixX3d actions(n, 3);
  bool interrupted = false;
  while (episode_ < budget && !interrupted) {
    const int k = static_cast<int>(m.episode_rng.UniformInt(m.scenario_index.size()));
    const int scenario = m.scenario_index[static_cast<std::size_t>(k)];
    const WorldModel& model = env.model(scenario);
    const int variant = static_cast<int>(m.episode_rng.UniformInt(model.variants().size()));
    const std::uint64_t seed = m.episode_rng.NextU64();
    const MultiAgentObs* obs = &env.Reset(seed, scenario, variant);
    double team_return = 0.0;
    int overridden = 0;
    while (!env.done()) {
      if (stop && stop->load()) {
        interrupted = true;
        break;
      }
      obs_now = obs->current;
      for (int i = 0; i < n; ++i) active[static_cast<std::size_t>(i)] = !env.state().arrived[static_cast<std::size_t>(i)];
      m.learner.Act(*obs, /*deterministic=*/false, &action, &raw, &log_prob);
      actions = action.cast<double>();
      const StepResult& r = env.Step(actions);
      obs = &r.obs;
      obs_next = r.obs.current;
      // As the MASAC trainer: terminal = all arrived or a terminating collision; the horizon is a
      // truncation and bootstraps from V(s_T).
      const bool terminal = env.state().AllArrived() || (r.done && !env.state().truncated);
      MappoStep step;
      step.obs = &obs_now;
      step.next_obs = &obs_next;
      step.raw_action = &raw;
      step.log_prob = &log_prob;
      step.active = &active;
      step.reward = static_cast<float>(r.reward);
      step.terminated = terminal;
      step.end = r.done;
      m.buffer.Add(step);
      for (int i = 0; i < n; ++i) overridden += r.info.intervention_active[static_cast<std::size_t>(i)];
      team_return += r.reward;
      ++env_steps_;
    }
    if (interrupted) break;
    ++episode_;
    if (++m.episodes_in_buffer >= config_.rl.rollout_episodes) {
      const MappoUpdateStats s = m.learner.Update(m.buffer);
      m.buffer.Clear();
      m.episodes_in_buffer = 0;
      ++m.updates;
      if (!s.nonfinite.empty()) {
        LogEvent(Json({{"event", "nonfinite_update"}, {"episode", episode_}, {"update", m.updates},
                       {"skipped", s.skipped}, {"what", s.nonfinite}})
                     .dump());
        const int limit = config_.train.max_nonfinite_updates;
        COOPNAV_THROW_UNLESS(++m.nonfinite < limit, "training stopped: " << limit
                                                        << " non-finite MAPPO updates in a row at update " << m.updates
                                                        << " (train.max_nonfinite_updates); last: " << s.nonfinite);
      } else {
        m.nonfinite = 0;
      }
      m.last = s;
    }
    const WorldState& st = env.state();
    MappoEpisodeLog log;
    log.episode = episode_;
    log.scenario = model.scenario().name;
    log.variant = model.variants()[static_cast<std::size_t>(variant)].id;
    log.steps = st.step;
    log.team_return = team_return;
    log.all_arrived = st.AllArrived();
    for (int i = 0; i < n; ++i)
      for (int c : st.collision_count[static_cast<std::size_t>(i)]) log.collisions += c;
    log.intervention_rate = AgentStepRate(overridden, static_cast<double>(st.step * n));
    detail::PushRecentOutcome(&m.recent, config_.train.log_window, log.all_arrived, log.collisions > 0, &log.recent_eta,
                              &log.recent_xi);
    log.env_steps = env_steps_;
    log.updates = m.updates;
    log.last_update = m.last;
    for (int a = 0; a < m.learner.num_actors(); ++a) log.log_std += m.learner.log_std(a).value.mean();
    log.log_std /= m.learner.num_actors();
    log.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - m.start).count();
    {
      std::ofstream out = detail::RunDirectory(run_dir_).AppendEpisodes();
      const MappoUpdateStats& u = log.last_update;
      out << log.episode << "," << log.scenario << "," << log.scenario << "," << log.variant << "," << log.steps << ","
          << log.team_return << "," << log.all_arrived << "," << log.collisions << "," << log.intervention_rate << ","
          << log.recent_eta << "," << log.recent_xi << "," << log.env_steps << "," << log.updates << "," << u.value_loss
          << "," << u.policy_loss << "," << u.entropy << "," << u.approx_kl << "," << u.clip_fraction << ","
          << u.explained_variance << "," << log.log_std << "," << log.seconds << "\n";
    }
    if (on_episode) on_episode(log);
    if (episode_ % config_.eval.interval == 0) {
      ++evaluations_;
      for (const auto& name : config_.scenarios) {
        const MetricSummary e = Evaluate(name, config_.eval.episodes,
                                         config_.seed * 1000003ULL + static_cast<std::uint64_t>(evaluations_));
        LogEvent(Json({{"event", "evaluation"}, {"episode", episode_}, {"env_steps", env_steps_}, {"scenario", name},
                       {"eta", e.eta}, {"xi", e.xi}, {"terminal_distance", e.terminal_distance}, {"spl", e.spl},
                       {"episode_length", e.episode_length}})
                     .dump());
      }
      m.learner.Save(detail::RunDirectory(run_dir_).policy());
    }
    if (episode_ % config_.train.checkpoint_interval == 0) SaveCheckpoint();
  }
  summary.interrupted = interrupted;
  // Before the final evaluation, which advances the acting stream: a resumed run continues from
  // the state an uninterrupted one had here. Not twice for the same state (a budget that is a
  // multiple of train.checkpoint_interval, or a resumed run with nothing left to do).
  if (interrupted || checkpoint_episode_ != episode_) SaveCheckpoint();
  m.learner.Save(detail::RunDirectory(run_dir_).policy());
  if (!interrupted) {
    for (const auto& name : config_.train.final_eval) {
      const MetricSummary e = Evaluate(name, config_.eval.episodes, config_.seed * 7919ULL + 1);
      LogEvent(Json({{"event", "final_evaluation"}, {"episode", episode_}, {"scenario", name}, {"eta", e.eta},
                     {"xi", e.xi}, {"terminal_distance", e.terminal_distance}, {"spl", e.spl},
                     {"intervention_rate", e.intervention_rate}})
                   .dump());
    }
    // Evaluation advanced the acting stream: the file holds the learner exactly as it ends.
    m.learner.Save(detail::RunDirectory(run_dir_).policy());
  }
  summary.episodes = episode_;
  summary.env_steps = env_steps_;
  summary.updates = m.updates;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - m.start).count();
  LogEvent(Json({{"event", "end"}, {"episode", episode_}, {"env_steps", env_steps_}, {"updates", m.updates},
                 {"interrupted", interrupted}, {"seconds", summary.seconds}})
               .dump());
  return summary;
}

namespace {

// The latest update's statistics, as state.json holds them (episodes.csv repeats them per row):
// the float fields by name, then steps, nonfinite and skipped. A non-finite one is written as null.
constexpr std::pair<const char*, float MappoUpdateStats::*> kUpdateFloats[] = {
    {"value_loss", &MappoUpdateStats::value_loss},       {"policy_loss", &MappoUpdateStats::policy_loss},
    {"entropy", &MappoUpdateStats::entropy},             {"approx_kl", &MappoUpdateStats::approx_kl},
    {"clip_fraction", &MappoUpdateStats::clip_fraction}, {"advantage_mean", &MappoUpdateStats::advantage_mean},
    {"return_mean", &MappoUpdateStats::return_mean},     {"explained_variance", &MappoUpdateStats::explained_variance}};

Json UpdateStatsJson(const MappoUpdateStats& u) {
  Json j = {{"steps", u.steps}, {"nonfinite", u.nonfinite}, {"skipped", u.skipped}};
  for (const auto& [key, field] : kUpdateFloats) j[key] = u.*field;
  return j;
}

MappoUpdateStats UpdateStatsFromJson(const JsonView& v) {
  std::vector<std::string> keys = {"steps", "nonfinite", "skipped"};
  for (const auto& f : kUpdateFloats) keys.push_back(f.first);
  v.ExpectOnlyKeys(keys);
  MappoUpdateStats u;
  for (const auto& [key, field] : kUpdateFloats) {
    const JsonView x = v[key];
    u.*field = x.json().is_null() ? std::nanf("") : static_cast<float>(x.Number());
  }
  u.steps = static_cast<int>(v["steps"].Integer());
  u.nonfinite = v["nonfinite"].String();
  u.skipped = v["skipped"].Bool();
  return u;
}

}  // namespace

void MappoTrainer::SaveCheckpoint() {
  Impl& m = *impl_;
  // An episode cut off by a stop request is not part of the state: a resumed run flies a fresh
  // episode under its number (as the MASAC trainer).
  m.buffer.DropUnfinishedEpisode();
  const nn::TensorMap learner_tensors = m.learner.StateTensors();
  // A non-finite network is never checkpointed: the last good checkpoint stays LATEST.
  detail::RequireFinite(learner_tensors, run_dir_, "checkpoint", episode_);
  const std::string learner_bytes = nn::EncodeSafetensors(learner_tensors);
  nn::TensorMap rollout;
  m.buffer.SaveTensors("rollout.", &rollout);
  const std::string rollout_bytes = nn::EncodeSafetensors(rollout);
  Json recent = Json::array();
  for (const auto& [a, c] : m.recent) recent.push_back({a, c});
  const Json state = {{"algorithm", "mappo"},
                      {"episode", episode_},
                      {"env_steps", env_steps_},
                      {"updates", m.updates},
                      {"evaluations", evaluations_},
                      {"episodes_in_rollout", m.episodes_in_buffer},
                      {"nonfinite_in_a_row", m.nonfinite},
                      {"episode_rng", detail::RngJson(m.episode_rng)},
                      {"recent", recent},
                      {"last_update", UpdateStatsJson(m.last)},
                      {"learner_fnv1a", detail::Hex(detail::Fnv1a(learner_bytes))},
                      {"rollout_fnv1a", detail::Hex(detail::Fnv1a(rollout_bytes))}};
  const std::string name = detail::WriteCheckpoint(
      run_dir_, episode_, {{"learner.safetensors", learner_bytes}, {"rollout.safetensors", rollout_bytes}}, state);
  LogEvent(Json({{"event", "checkpoint"}, {"episode", episode_}, {"path", name}}).dump());
  checkpoint_episode_ = episode_;
}

void MappoTrainer::Resume() {
  Impl& m = *impl_;
  const auto [dir, state] = detail::ReadLatestCheckpoint(run_dir_);
  const std::string source = dir + "/state.json";
  const JsonView v(state, source);
  COOPNAV_THROW_UNLESS(v.Has("algorithm") && v["algorithm"].String() == "mappo",
                       source << ": not a MAPPO checkpoint (a MASAC run directory? its config.json says mappo)");
  const std::string learner_path = dir + "/learner.safetensors", rollout_path = dir + "/rollout.safetensors";
  const std::string learner_bytes = detail::ReadCheckedFile(dir, "learner.safetensors", v, "learner_fnv1a", std::size_t{4} << 30);
  const std::string rollout_bytes = detail::ReadCheckedFile(dir, "rollout.safetensors", v, "rollout_fnv1a", std::size_t{4} << 30);
  m.learner.LoadStateTensors(nn::DecodeSafetensors(learner_bytes, learner_path).tensors, learner_path);
  m.buffer.LoadTensors(nn::DecodeSafetensors(rollout_bytes, rollout_path).tensors, "rollout.", rollout_path);
  COOPNAV_THROW_UNLESS(m.buffer.complete(), rollout_path << ": the rollout ends inside an episode");
  episode_ = static_cast<int>(v["episode"].IntegerIn(0, INT32_MAX));
  env_steps_ = v["env_steps"].IntegerIn(0, INT64_MAX);
  m.updates = v["updates"].IntegerIn(0, INT64_MAX);
  evaluations_ = static_cast<int>(v["evaluations"].IntegerIn(0, INT32_MAX));
  m.episodes_in_buffer = static_cast<int>(v["episodes_in_rollout"].IntegerIn(0, config_.rl.rollout_episodes - 1));
  m.nonfinite = static_cast<int>(v["nonfinite_in_a_row"].IntegerIn(0, INT32_MAX));
  m.episode_rng.set_state(detail::RngFromJson(v["episode_rng"]));
  m.recent.clear();
  const JsonView recent = v["recent"];
  for (std::size_t k = 0; k < recent.Size(); ++k) m.recent.emplace_back(recent[k][0].Bool(), recent[k][1].Bool());
  m.last = UpdateStatsFromJson(v["last_update"]);
  detail::RunDirectory(run_dir_).TrimLogs(kMappoCsvHeader, fs::path(dir).filename().string(), episode_, m.updates);
  LogEvent(Json({{"event", "resume"}, {"episode", episode_}, {"checkpoint", dir}}).dump());
  checkpoint_episode_ = episode_;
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
