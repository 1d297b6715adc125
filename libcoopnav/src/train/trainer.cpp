#include "coopnav/train/trainer.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/env/scenario.hpp"
#include "coopnav/obs/layout.hpp"
#include "coopnav/rl/demo_buffer.hpp"
#include "coopnav/rl/masac.hpp"
#include "coopnav/rl/replay_buffer.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/rollout.hpp"
#include "coopnav/train/learned_policy.hpp"
#include "core/json.hpp"
#include "rl/tensor_io.hpp"
#include "train/checkpoint.hpp"
#include "train/recent_outcomes.hpp"

namespace coopnav {
namespace fs = std::filesystem;
using detail::Fnv1a;
using detail::Hex;
using detail::Json;
using detail::ReadLatestCheckpoint;
using detail::RequireFinite;
using detail::RngFromJson;
using detail::RngJson;

namespace {

constexpr const char* kEpisodeCsvHeader =
    "episode,stage,scenario,variant,steps,team_return,all_arrived,collisions,intervention_rate,recent_eta,recent_xi,"
    "env_steps,updates,critic_loss,actor_loss,bc_loss,alpha,beta_coop,replay_size,coop_occupancy,ind_occupancy,"
    "safety_rate,safety_correction,seconds";
constexpr const char* kParamTraceHeader = "update,learner_fnv1a";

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

// Adds the wall-clock seconds of f() to *seconds and returns what f returns.
template <typename F>
decltype(auto) Timed(double* seconds, F&& f) {
  struct Clock {
    double* out;
    std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
    ~Clock() { *out += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); }
  } clock{seconds};
  return f();
}

}  // namespace

struct Trainer::Impl {
  Impl(const TrainConfig& c, int num_agents, Rng& root)
      : learner(c.rl, num_agents, root),
        replay(c.rl.replay_capacity, num_agents, c.rl.window),
        demos(c.rl, num_agents, c.rl.window),
        train_env(
            [&] {
              SimConfig s = c.sim;
              s.terminate_on_collision = s.terminate_on_collision || c.train.terminate_on_collision;
              s.max_steps = CappedSteps(s.max_steps, c.train.max_episode_steps);
              return s;
            }(),
            c.task),
        eval_env(c.sim, [&] {
          TaskConfig t = c.task;
          t.intervention.enabled = c.eval.intervention;
          return t;
        }()),
        acting(&learner, /*deterministic=*/false),
        evaluating(&learner, c.eval.deterministic) {}

  MasacLearner learner;
  ReplayBuffer replay;
  DemoBuffers demos;
  NavEnv train_env;
  NavEnv eval_env;
  LearnedPolicy acting;
  LearnedPolicy evaluating;
  Rng episode_rng{0};  // stage, variant and seed of each episode
  Rng warmup_rng{0};   // uniform warm-up actions
  Rng sample_rng{0};   // replay and demo minibatches
  ReplayBatch batch;
  BcBatch bc;
  std::deque<std::pair<bool, bool>> recent;  // (all arrived, any collision) of recent episodes
  std::vector<ScenarioType> stage_types;                    // (stages) the type of each stage
  std::vector<std::pair<ScenarioType, int>> variety;        // curriculum.variety members: (type, train_env index)
  int nonfinite_in_a_row = 0;
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
};

struct Trainer::EpisodeResult {
  EpisodeRecord record;
  double team_return = 0.0;
  double critic_loss = 0.0, actor_loss = 0.0, bc_loss = 0.0, alpha = 0.0;
  int updates = 0;
  bool interrupted = false;
};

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

Trainer::Trainer(const TrainConfig& config, std::string run_dir)
    : config_(config),
      run_dir_(std::move(run_dir)),
      curriculum_(config.curriculum, Thresholds(config.curriculum, config.sim.uav.radius)) {
  Rng root(config_.seed);
  Rng learner_rng = root.Fork(1);
  impl_ = std::make_unique<Impl>(config_, NumAgents(config_.curriculum, config_.sim.uav.radius), learner_rng);
  impl_->episode_rng = root.Fork(2);
  impl_->warmup_rng = root.Fork(3);
  impl_->sample_rng = root.Fork(4);
  for (const auto& name : config_.curriculum.stages) {
    const int index = impl_->train_env.ScenarioIndex(name);
    impl_->eval_env.ScenarioIndex(name);
    impl_->stage_types.push_back(impl_->train_env.model(index).scenario().type);
  }
  // Training variety after the stages, so stage s stays train_env scenario s.
  for (const auto& pool : config_.curriculum.variety) {
    for (const int index : impl_->train_env.ScenarioPool(pool)) {
      const Scenario& s = impl_->train_env.model(index).scenario();
      COOPNAV_THROW_UNLESS(s.num_agents() == impl_->learner.num_agents(),
                           "curriculum.variety: " << s.name << " has " << s.num_agents() << " agents, the stages "
                                                  << impl_->learner.num_agents());
      impl_->variety.emplace_back(s.type, index);
    }
  }
  // Only now, with every scenario loaded and checked, is anything written.
  detail::RunDirectory(run_dir_).Create(TrainConfigToJson(config_), kEpisodeCsvHeader);
}

Trainer::~Trainer() = default;

MasacLearner& Trainer::learner() { return impl_->learner; }

std::uint64_t Trainer::ParameterHash() const {
  const nn::TensorMap t = impl_->learner.StateTensors();
  std::uint64_t h = 1469598103934665603ULL;
  for (const auto& [name, tensor] : t) {
    h = Fnv1a(name, h);
    h = Fnv1a(std::string(reinterpret_cast<const char*>(tensor.data.data()), tensor.data.size() * sizeof(float)), h);
  }
  return h;
}

void Trainer::LogEvent(const std::string& json_line) { detail::RunDirectory(run_dir_).AppendEvent(json_line); }

void Trainer::AppendParamTrace() {
  const std::string path = detail::RunDirectory(run_dir_).param_trace();
  const bool fresh = !fs::exists(path);
  std::ofstream out(path, std::ios::app);
  if (fresh) out << kParamTraceHeader << "\n";
  out << updates_ << "," << Hex(ParameterHash()) << "\n";
}

void Trainer::AppendEpisodeRow(const EpisodeLog& l) {
  std::ofstream out = detail::RunDirectory(run_dir_).AppendEpisodes();
  out << l.episode << "," << l.stage << "," << l.scenario << "," << l.variant << "," << l.steps << "," << l.team_return << ","
      << l.all_arrived << "," << l.collisions << "," << l.intervention_rate << "," << l.recent_eta << "," << l.recent_xi << ","
      << l.env_steps << "," << l.updates << "," << l.critic_loss << "," << l.actor_loss << "," << l.bc_loss << "," << l.alpha
      << "," << l.beta_coop << "," << l.replay_size << "," << l.coop_occupancy << "," << l.ind_occupancy << ","
      << l.safety_rate << "," << l.safety_correction << "," << l.seconds << "\n";
}

int Trainer::VarietyScenario() {
  Impl& m = *impl_;
  const CurriculumConfig& c = config_.curriculum;
  if (m.variety.empty() || c.variety_share <= 0.0) return -1;
  if (m.episode_rng.Uniform() >= c.variety_share) return -1;
  std::array<bool, 4> reached{};  // by ScenarioType
  for (const int s : curriculum_.mastered()) reached[static_cast<std::size_t>(m.stage_types[s])] = true;
  if (curriculum_.current_stage() >= 0) reached[static_cast<std::size_t>(m.stage_types[curriculum_.current_stage()])] = true;
  std::vector<int> eligible;
  for (const auto& [type, index] : m.variety)
    if (reached[static_cast<std::size_t>(type)]) eligible.push_back(index);
  if (eligible.empty()) return -1;
  return eligible[m.episode_rng.UniformInt(eligible.size())];
}

Trainer::EpisodeResult Trainer::RunEpisode(int stage, int scenario, bool training, const std::atomic<bool>* stop) {
  Impl& m = *impl_;
  NavEnv& env = m.train_env;
  const WorldModel& model = env.model(scenario);
  const int num_variants = static_cast<int>(model.variants().size());
  const int variant = static_cast<int>(m.episode_rng.UniformInt(static_cast<std::uint64_t>(num_variants)));
  const std::uint64_t seed = m.episode_rng.NextU64();
  const MultiAgentObs* obs = Timed(&timing_.env, [&] { return &env.Reset(seed, scenario, variant); });
  const int n = env.num_agents();
  EpisodeResult result;
  EpisodeRecord& rec = result.record;
  rec.scenario = model.scenario().name;
  rec.variant = model.variants()[variant].id;
  rec.intervention_steps.assign(n, 0);
  rec.path_length.assign(n, 0.0);

  EpisodeTrajectory trajectory;
  trajectory.scenario_id = stage;
  trajectory.pair_id = variant;
  const int horizon = model.scenario().max_steps;
  trajectory.observations.resize(horizon, n * kObsDim);
  trajectory.actions.resize(horizon, n * kActionDim);

  RlMatrix obs_now(n, kObsDim), obs_next(n, kObsDim), stored(n, kActionDim);
  Eigen::MatrixX3d actions(n, 3);
  const MasacConfig& rl = config_.rl;
  int t = 0;
  std::vector<Eigen::Vector3d> last = env.state().position;
  while (!env.done()) {
    if (stop && stop->load()) {
      result.interrupted = true;
      break;
    }
    obs_now = obs->current;
    if (training && env_steps_ < rl.warmup_steps) {
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) actions(i, c) = m.warmup_rng.Uniform(-1.0, 1.0);
    } else {
      Timed(&timing_.acting, [&] { m.acting.Act(*obs, m.warmup_rng, &actions); });
    }
    const StepResult& r = Timed(&timing_.env, [&]() -> const StepResult& { return env.Step(actions); });
    obs = &r.obs;
    obs_next = r.obs.current;
    stored = env.buffer_actions().cast<float>();  // the executed action, or the proposed one (safety.replay_action)
    const bool terminal = env.state().AllArrived() || (r.done && !env.state().truncated);
    TeamStep step;
    step.obs = &obs_now;
    step.next_obs = &obs_next;
    step.action = &stored;
    step.reward = static_cast<float>(r.reward);
    step.done = terminal;
    step.episode_start = t == 0;
    step.scenario_id = stage;
    step.pair_id = variant;
    m.replay.Add(step);
    for (int i = 0; i < n; ++i) {
      trajectory.observations.block(t, i * kObsDim, 1, kObsDim) = obs_now.row(i);
      trajectory.actions.block(t, i * kActionDim, 1, kActionDim) = stored.row(i);
      rec.intervention_steps[i] += r.info.intervention_active[i];
      rec.path_length[i] += (env.state().position[i] - last[i]).norm();
      last[i] = env.state().position[i];
    }
    RecordSafetyStep(r.info, &rec);
    result.team_return += r.reward;
    ++t;
    if (!training) continue;
    ++env_steps_;
    if (env_steps_ >= rl.warmup_steps && env_steps_ % rl.update_interval == 0 && m.replay.size() >= rl.batch_size) {
      for (int u = 0; u < rl.updates_per_interval; ++u) {
        const BcBatch* bc = nullptr;
        Timed(&timing_.sampling, [&] {
          m.replay.Sample(rl.batch_size, m.sample_rng, &m.batch);
          if (rl.bc && rl.demo_buffers) {
            m.demos.SampleBc(m.sample_rng, &m.bc);
            bc = &m.bc;
          }
        });
        const UpdateStats s = Timed(&timing_.update, [&] { return m.learner.Update(m.batch, bc); });
        ++updates_;
        if (config_.train.trace_params) AppendParamTrace();
        // The learner found a NaN/Inf and refused the steps it touched (before applying them).
        if (!s.nonfinite.empty()) {
          ++m.nonfinite_in_a_row;
          LogEvent(Json({{"event", "nonfinite_update"}, {"episode", episode_}, {"update", updates_},
                         {"skipped", s.skipped}, {"what", s.nonfinite}, {"in_a_row", m.nonfinite_in_a_row}})
                       .dump());
          COOPNAV_THROW_UNLESS(m.nonfinite_in_a_row < config_.train.max_nonfinite_updates,
                               "training stopped: " << m.nonfinite_in_a_row << " non-finite updates in a row "
                                                    << "(train.max_nonfinite_updates) at update " << updates_
                                                    << ", episode " << episode_ + 1 << "; last: " << s.nonfinite
                                                    << "; the newest checkpoint (LATEST) is the last finite one");
          continue;
        }
        m.nonfinite_in_a_row = 0;
        ++result.updates;
        result.critic_loss += s.critic_loss;
        double actor = 0, bcl = 0, alpha = 0;
        for (int i = 0; i < n; ++i) {
          actor += s.actor_loss[i];
          bcl += s.bc_loss[i];
          alpha += s.alpha[i];
        }
        result.actor_loss += actor / n;
        result.bc_loss += bcl / n;
        result.alpha += alpha / n;
      }
    }
  }
  if (result.updates > 0) {
    result.critic_loss /= result.updates;
    result.actor_loss /= result.updates;
    result.bc_loss /= result.updates;
    result.alpha /= result.updates;
  }
  const WorldState& s = env.state();
  RecordEpisodeEnd(s, &rec);
  trajectory.arrival_step.assign(n, -1);
  for (int i = 0; i < n; ++i) {
    trajectory.collisions += rec.collisions[i];
    // The demo buffers count arrival as the step index t of the transition that arrived.
    if (s.arrival_step[i] > 0) trajectory.arrival_step[i] = s.arrival_step[i] - 1;
  }
  if (!result.interrupted && t > 0) {
    trajectory.observations.conservativeResize(t, Eigen::NoChange);
    trajectory.actions.conservativeResize(t, Eigen::NoChange);
    // Individual demos only from the stage being learned (Algorithm 1: "same stage and pair").
    StageInfo info;
    info.scenario_id = curriculum_.current_stage();
    info.pair_id = variant;
    m.demos.OnEpisodeEnd(trajectory, info);
  }
  return result;
}

StageEvaluation Trainer::EvaluateStage(int stage) {
  const MetricSummary s = Evaluate(config_.curriculum.stages.at(stage), config_.curriculum.eval_episodes,
                                   config_.seed * 1000003ULL + static_cast<std::uint64_t>(++evaluations_));
  return {s.eta, s.xi};
}

MetricSummary Trainer::Evaluate(const std::string& scenario, int episodes, std::uint64_t seed) {
  NavEnv& env = impl_->eval_env;
  return Timed(&timing_.evaluation,
               [&] { return RunRollouts(&env, env.ScenarioPool(scenario), &impl_->evaluating, episodes, seed).summary; });
}

void Trainer::Prefill(const std::vector<int>& stages, const std::atomic<bool>* stop) {
  for (int s : stages) {
    for (int k = 0; k < config_.curriculum.prefill_episodes; ++k) {
      if (stop && stop->load()) return;
      RunEpisode(s, s, /*training=*/false, stop);
    }
    LogEvent(Json({{"event", "prefill"}, {"episode", episode_}, {"stage", config_.curriculum.stages[s]},
                   {"episodes", config_.curriculum.prefill_episodes}, {"replay_size", impl_->replay.size()}})
                 .dump());
  }
}

void Trainer::ApplyLearningRateSchedule() {
  const CurriculumConfig& c = config_.curriculum;
  const double scale = std::max(c.lr_min_scale, std::pow(c.lr_decay, passes_));
  impl_->learner.set_learning_rate_scale(static_cast<float>(scale));
}

void Trainer::HandleEvaluation(const std::atomic<bool>* stop) {
  const int stage = curriculum_.current_stage();
  const StageEvaluation current = EvaluateStage(stage);
  const CurriculumEvent e = curriculum_.OnEvaluation(current, [this](int s) { return EvaluateStage(s); });
  Json j = {{"event", "evaluation"}, {"episode", episode_}, {"env_steps", env_steps_},
            {"stage", config_.curriculum.stages[stage]}, {"eta", current.eta}, {"xi", current.xi}, {"passed", e.passed}};
  if (e.passed) {
    j["retrospective"] = StageResultsJson(config_.curriculum.stages, e);
    j["reinstated"] = StageNamesJson(config_.curriculum.stages, e.reinstated);
    j["next_stage"] = e.next_stage >= 0 ? Json(config_.curriculum.stages[e.next_stage]) : Json(nullptr);
    if (config_.train.keep_pass_policies) {
      // Before the learning-rate change: the saved optimiser state is the one that passed.
      // A stage given as a file path is named by its stem.
      const std::string stem = fs::path(config_.curriculum.stages[stage]).stem().string();
      const std::string name = "passes/" + stem + "-episode-" + std::to_string(episode_) + ".safetensors";
      RequireFinite(impl_->learner.StateTensors(), run_dir_, "save the policy of the pass at", episode_);
      fs::create_directories(run_dir_ + "/passes");
      impl_->learner.Save(run_dir_ + "/" + name);
      j["policy"] = name;
    }
    ++passes_;
    ApplyLearningRateSchedule();
    j["lr_scale"] = impl_->learner.learning_rate_scale();
  }
  LogEvent(j.dump());
  if (e.passed && !curriculum_.finished()) Prefill(e.prefill, stop);
}

TrainSummary Trainer::Run(int max_episodes, const std::atomic<bool>* stop, const std::function<void(const EpisodeLog&)>& on_episode) {
  Impl& m = *impl_;
  const int budget = max_episodes > 0 ? max_episodes : config_.episodes;
  TrainSummary summary;
  while (episode_ < budget && !curriculum_.finished()) {
    if (stop && stop->load()) break;
    int stage = curriculum_.NextEpisodeStage(m.episode_rng);
    int scenario = stage;
    if (const int v = VarietyScenario(); v >= 0) {
      stage = curriculum_.num_stages();  // the replay and demo tag of variety episodes
      scenario = v;
    }
    EpisodeResult r = RunEpisode(stage, scenario, /*training=*/true, stop);
    if (r.interrupted) break;
    ++episode_;
    EpisodeLog log;
    log.episode = episode_;
    log.stage = config_.curriculum.stages[curriculum_.current_stage()];
    log.scenario = r.record.scenario;
    log.variant = r.record.variant;
    log.steps = r.record.steps;
    log.team_return = r.team_return;
    log.all_arrived = r.record.AllArrived();
    for (int c : r.record.collisions) log.collisions += c;
    int overridden = 0;
    for (int c : r.record.intervention_steps) overridden += c;
    log.intervention_rate = AgentStepRate(overridden, static_cast<double>(r.record.steps * r.record.num_agents()));
    int corrected = 0;
    for (int c : r.record.safety_steps) corrected += c;
    log.safety_rate = AgentStepRate(corrected, static_cast<double>(r.record.steps * r.record.num_agents()));
    log.safety_correction = corrected > 0 ? r.record.safety_correction_sum / corrected : 0.0;
    detail::PushRecentOutcome(&m.recent, config_.train.log_window, r.record.AllArrived(), r.record.AnyCollision(),
                              &log.recent_eta, &log.recent_xi);
    log.env_steps = env_steps_;
    log.updates = updates_;
    log.critic_loss = r.critic_loss;
    log.actor_loss = r.actor_loss;
    log.bc_loss = r.bc_loss;
    log.alpha = r.alpha;
    log.beta_coop = m.demos.Beta();
    log.replay_size = m.replay.size();
    log.coop_occupancy = m.demos.coop().occupancy();
    for (int i = 0; i < m.learner.num_agents(); ++i) log.ind_occupancy += m.demos.individual(i).occupancy();
    log.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - m.start).count();
    AppendEpisodeRow(log);
    if (on_episode) on_episode(log);
    if (episode_ % config_.curriculum.eval_interval == 0) HandleEvaluation(stop);
    if (episode_ % config_.train.checkpoint_interval == 0) SaveCheckpoint();
  }
  summary.interrupted = stop && stop->load();
  SaveCheckpoint();
  m.learner.Save(detail::RunDirectory(run_dir_).policy());
  if (!summary.interrupted) {
    // Zero-shot evaluation on held-out scenarios (e.g. maze_mix), after training.
    for (const auto& name : config_.train.final_eval) {
      const MetricSummary e = Evaluate(name, config_.curriculum.eval_episodes, config_.seed * 7919ULL + 1);
      LogEvent(Json({{"event", "final_evaluation"}, {"episode", episode_}, {"scenario", name}, {"eta", e.eta}, {"xi", e.xi},
                     {"terminal_distance", e.terminal_distance}, {"spl", e.spl}, {"intervention_rate", e.intervention_rate}})
                   .dump());
    }
  }
  summary.episodes = episode_;
  summary.env_steps = env_steps_;
  summary.updates = updates_;
  summary.finished_curriculum = curriculum_.finished();
  for (int s : curriculum_.mastered()) summary.mastered.push_back(config_.curriculum.stages[s]);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - m.start).count();
  LogEvent(Json({{"event", "end"}, {"episode", episode_}, {"env_steps", env_steps_}, {"updates", updates_},
                 {"finished_curriculum", summary.finished_curriculum}, {"interrupted", summary.interrupted},
                 {"mastered", summary.mastered}, {"seconds", summary.seconds}})
               .dump());
  return summary;
}

void Trainer::SaveCheckpoint() {
  Impl& m = *impl_;
  const nn::TensorMap learner_tensors = m.learner.StateTensors();
  // A non-finite network is never checkpointed: the last good checkpoint stays LATEST.
  RequireFinite(learner_tensors, run_dir_, "checkpoint", episode_);
  const std::string learner_bytes = nn::EncodeSafetensors(learner_tensors);
  nn::TensorMap buffers;
  m.replay.SaveTensors("replay.", &buffers);
  m.demos.SaveTensors("demo.", &buffers);
  const std::string buffer_bytes = nn::EncodeSafetensors(buffers);
  Json state = {{"episode", episode_},
                {"env_steps", env_steps_},
                {"updates", updates_},
                {"evaluations", evaluations_},
                {"passes", passes_},
                {"mastered", curriculum_.mastered()},
                {"queue", curriculum_.queue()},
                {"episode_rng", RngJson(m.episode_rng)},
                {"warmup_rng", RngJson(m.warmup_rng)},
                {"sample_rng", RngJson(m.sample_rng)},
                {"learner_fnv1a", Hex(Fnv1a(learner_bytes))},
                {"buffers_fnv1a", Hex(Fnv1a(buffer_bytes))}};
  Json recent = Json::array();
  for (const auto& [a, c] : m.recent) recent.push_back({a, c});
  state["recent"] = recent;
  const std::string name = detail::WriteCheckpoint(
      run_dir_, episode_, {{"learner.safetensors", learner_bytes}, {"buffers.safetensors", buffer_bytes}}, state);
  LogEvent(Json({{"event", "checkpoint"}, {"episode", episode_}, {"path", name}}).dump());
}

void Trainer::Resume() {
  Impl& m = *impl_;
  const auto [dir, state] = ReadLatestCheckpoint(run_dir_);
  const std::string source = dir + "/state.json";
  const detail::JsonView v(state, source);
  const std::string learner_bytes = detail::ReadCheckedFile(dir, "learner.safetensors", v, "learner_fnv1a", std::size_t{4} << 30);
  const std::string buffer_bytes = detail::ReadCheckedFile(dir, "buffers.safetensors", v, "buffers_fnv1a", std::size_t{16} << 30);
  m.learner.LoadStateTensors(nn::DecodeSafetensors(learner_bytes, dir + "/learner.safetensors").tensors,
                             dir + "/learner.safetensors");
  const nn::TensorMap buffers = nn::DecodeSafetensors(buffer_bytes, dir + "/buffers.safetensors").tensors;
  m.replay.LoadTensors(buffers, "replay.", dir + "/buffers.safetensors");
  m.demos.LoadTensors(buffers, "demo.", dir + "/buffers.safetensors");
  episode_ = static_cast<int>(v["episode"].Integer());
  env_steps_ = v["env_steps"].Integer();
  updates_ = v["updates"].Integer();
  evaluations_ = static_cast<int>(v["evaluations"].Integer());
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
  m.episode_rng.set_state(RngFromJson(v["episode_rng"]));
  m.warmup_rng.set_state(RngFromJson(v["warmup_rng"]));
  m.sample_rng.set_state(RngFromJson(v["sample_rng"]));
  m.recent.clear();
  const detail::JsonView recent = v["recent"];
  for (std::size_t k = 0; k < recent.Size(); ++k) m.recent.emplace_back(recent[k][0].Bool(), recent[k][1].Bool());
  const detail::RunDirectory run(run_dir_);
  run.TrimLogs(kEpisodeCsvHeader, fs::path(dir).filename().string(), episode_, updates_);
  if (fs::exists(run.param_trace())) detail::KeepLogRowsUpTo(run.param_trace(), kParamTraceHeader, updates_);
  LogEvent(Json({{"event", "resume"}, {"episode", episode_}, {"checkpoint", dir}}).dump());
  // Startup evaluation (Algorithm 1): mastered stages are re-checked and prefilled.
  const CurriculumEvent e = curriculum_.StartupEvaluation([this](int s) { return EvaluateStage(s); });
  LogEvent(Json({{"event", "startup_evaluation"}, {"episode", episode_}, {"results", StageResultsJson(config_.curriculum.stages, e)},
                 {"reinstated", StageNamesJson(config_.curriculum.stages, e.reinstated)}})
               .dump());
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
  auto learner = std::make_unique<MasacLearner>(config.rl, n, rng);
  learner->Load(weights);
  if (config_out) *config_out = config;
  return learner;
}

}  // namespace coopnav
