#include <filesystem>
#include <fstream>

#include "coopnav/core/error.hpp"
#include "coopnav/obs/observation.hpp"
#include "rl/tensor_io.hpp"
#include "train/checkpoint.hpp"
#include "train/learners.hpp"

namespace coopnav::detail {

MasacAdapter::MasacAdapter(const TrainConfig& config, int num_agents, Rng& learner_rng, TrainLoop* loop,
                           std::function<int()> current_stage)
    : learner(config.rl, num_agents, learner_rng, ObservationLayout(config.task.obs)),
      replay(config.rl.replay_capacity, num_agents, config.rl.window, learner.obs_layout().dim()),
      demos(config.rl, num_agents, config.rl.window, learner.obs_layout().dim()),
      config_(config),
      loop_(loop),
      current_stage_(std::move(current_stage)),
      acting_(this),
      obs_now_(num_agents, learner.obs_layout().dim()),
      obs_next_(num_agents, learner.obs_layout().dim()),
      stored_(num_agents, kActionDim) {}

MasacAdapter::Acting::Acting(MasacAdapter* owner)
    : owner_(owner), learned_(&owner->learner, /*deterministic=*/false) {
  if (owner->config_.rl.warmup_policy == WarmupPolicy::kFollower)
    warmup_ = std::make_unique<PlannerFollowerPolicy>();
  else
    warmup_ = std::make_unique<RandomPolicy>();
}

bool MasacAdapter::Acting::WarmingUp() const {
  return owner_->training_ && owner_->loop_->counters.env_steps < owner_->config_.rl.warmup_steps;
}

void MasacAdapter::Acting::Act(const MultiAgentObs& obs, Rng& rng, Eigen::MatrixX3d* actions) {
  if (WarmingUp()) {
    warmup_->Act(obs, rng, actions);
  } else {
    Timed(&owner_->loop_->timing.acting, [&] { learned_.Act(obs, rng, actions); });
  }
}

void MasacAdapter::Acting::ActInWorld(const WorldModel& model, const WorldState& state, const MultiAgentObs& obs,
                                      Rng& rng, Eigen::MatrixX3d* actions) {
  if (WarmingUp()) {
    warmup_->ActInWorld(model, state, obs, rng, actions);
  } else {
    Timed(&owner_->loop_->timing.acting, [&] { learned_.Act(obs, rng, actions); });
  }
}

void MasacAdapter::BeginEpisode(int tag, int variant, int horizon, bool training) {
  training_ = training;
  t_ = 0;
  sums_ = EpisodeStats{};
  const int n = learner.num_agents();
  trajectory_ = EpisodeTrajectory{};
  trajectory_.scenario_id = tag;
  trajectory_.pair_id = variant;
  trajectory_.observations.resize(horizon, n * learner.obs_layout().dim());
  trajectory_.actions.resize(horizon, n * kActionDim);
}

void MasacAdapter::BeforeStep(const NavEnv& /*env*/, const MultiAgentObs& obs) { obs_now_ = obs.current; }

void MasacAdapter::AfterStep(const NavEnv& env, const StepResult& r) {
  obs_next_ = r.obs.current;
  stored_ = env.buffer_actions().cast<float>();  // the executed action, or the proposed one (safety.replay_action)
  TeamStep step;
  step.obs = &obs_now_;
  step.next_obs = &obs_next_;
  step.action = &stored_;
  step.reward = static_cast<float>(r.reward);
  step.done = env.state().AllArrived() || (r.done && !env.state().truncated);
  step.episode_start = t_ == 0;
  step.scenario_id = trajectory_.scenario_id;
  step.pair_id = trajectory_.pair_id;
  replay.Add(step);
  const int d = learner.obs_layout().dim();
  for (int i = 0; i < learner.num_agents(); ++i) {
    trajectory_.observations.block(t_, i * d, 1, d) = obs_now_.row(i);
    trajectory_.actions.block(t_, i * kActionDim, 1, kActionDim) = stored_.row(i);
  }
  ++t_;
}

void MasacAdapter::UpdateWhenDue(bool episode_end) {
  const MasacConfig& rl = config_.rl;
  TrainCounters& c = loop_->counters;
  if (episode_end || c.env_steps < rl.warmup_steps || c.env_steps % rl.update_interval != 0 ||
      replay.size() < rl.batch_size)
    return;
  TrainTiming& timing = loop_->timing;
  const int n = learner.num_agents();
  for (int u = 0; u < rl.updates_per_interval; ++u) {
    const BcBatch* bc = nullptr;
    Timed(&timing.sampling, [&] {
      replay.Sample(rl.batch_size, sample_rng, &batch_);
      if (rl.bc && rl.demo_buffers) {
        demos.SampleBc(sample_rng, &bc_);
        bc = &bc_;
      }
    });
    const UpdateStats s = Timed(&timing.update, [&] { return learner.Update(batch_, bc); });
    ++c.updates;
    if (config_.train.trace_params) AppendParamTrace();
    // The learner found a NaN/Inf and refused the steps it touched (before applying them).
    if (!s.nonfinite.empty()) {
      ++nonfinite_in_a_row_;
      loop_->LogEvent({{"event", "nonfinite_update"}, {"episode", c.episode}, {"update", c.updates},
                       {"skipped", s.skipped}, {"what", s.nonfinite}, {"in_a_row", nonfinite_in_a_row_}});
      COOPNAV_THROW_UNLESS(nonfinite_in_a_row_ < config_.train.max_nonfinite_updates,
                           "training stopped: " << nonfinite_in_a_row_ << " non-finite updates in a row "
                                                << "(train.max_nonfinite_updates) at update " << c.updates
                                                << ", episode " << c.episode + 1 << "; last: " << s.nonfinite
                                                << "; the newest checkpoint (LATEST) is the last finite one");
      continue;
    }
    nonfinite_in_a_row_ = 0;
    ++sums_.updates;
    sums_.critic_loss += s.critic_loss;
    double actor = 0, bcl = 0, alpha = 0;
    for (int i = 0; i < n; ++i) {
      actor += s.actor_loss[i];
      bcl += s.bc_loss[i];
      alpha += s.alpha[i];
    }
    sums_.actor_loss += actor / n;
    sums_.bc_loss += bcl / n;
    sums_.alpha += alpha / n;
  }
}

std::vector<LearnerColumn> MasacAdapter::LogColumns(const EpisodeRecord& record) {
  EpisodeStats m = sums_;
  if (m.updates > 0) {
    m.critic_loss /= m.updates;
    m.actor_loss /= m.updates;
    m.bc_loss /= m.updates;
    m.alpha /= m.updates;
  }
  int individual = 0;
  for (int i = 0; i < learner.num_agents(); ++i) individual += demos.individual(i).occupancy();
  int corrected = 0;
  for (int c : record.safety_steps) corrected += c;
  const double safety_rate = AgentStepRate(corrected, static_cast<double>(record.steps * record.num_agents()));
  return {{"critic_loss", false, m.critic_loss},
          {"actor_loss", false, m.actor_loss},
          {"bc_loss", false, m.bc_loss},
          {"alpha", false, m.alpha},
          {"beta_coop", false, demos.Beta()},
          {"replay_size", true, static_cast<double>(replay.size())},
          {"coop_occupancy", true, static_cast<double>(demos.coop().occupancy())},
          {"ind_occupancy", true, static_cast<double>(individual)},
          {"safety_rate", false, safety_rate},
          {"safety_correction", false, corrected > 0 ? record.safety_correction_sum / corrected : 0.0}};
}

void MasacAdapter::EndEpisode(const NavEnv& env, const EpisodeRecord& rec) {
  const WorldState& s = env.state();
  const int n = learner.num_agents();
  trajectory_.arrival_step.assign(n, -1);
  for (int i = 0; i < n; ++i) {
    trajectory_.collisions += rec.collisions[i];
    // The demo buffers count arrival as the step index t of the transition that arrived.
    if (s.arrival_step[i] > 0) trajectory_.arrival_step[i] = s.arrival_step[i] - 1;
  }
  if (t_ == 0) return;
  trajectory_.observations.conservativeResize(t_, Eigen::NoChange);
  trajectory_.actions.conservativeResize(t_, Eigen::NoChange);
  // Individual demos only from the stage being learned (Algorithm 1: "same stage and pair").
  StageInfo info;
  info.scenario_id = current_stage_();
  info.pair_id = trajectory_.pair_id;
  demos.OnEpisodeEnd(trajectory_, info);
}

std::uint64_t MasacAdapter::ParameterHash() const { return HashTensors(learner.StateTensors()); }

void MasacAdapter::AppendParamTrace() const {
  const std::string path = loop_->run().param_trace();
  const bool fresh = !std::filesystem::exists(path);
  std::ofstream out(path, std::ios::app);
  if (fresh) out << kParamTraceHeader << "\n";
  out << loop_->counters.updates << "," << Hex(ParameterHash()) << "\n";
}

void MasacAdapter::AddCheckpoint(std::vector<std::pair<std::string, std::string>>* files, Json* state) {
  const nn::TensorMap learner_tensors = learner.StateTensors();
  // A non-finite network is never checkpointed: the last good checkpoint stays LATEST.
  RequireFinite(learner_tensors, loop_->run().dir(), "checkpoint", loop_->counters.episode);
  nn::Metadata learner_metadata;
  RecordObsLayout(learner.obs_layout(), &learner_metadata);
  const std::string learner_bytes = nn::EncodeSafetensors(learner_tensors, learner_metadata);
  nn::TensorMap buffers;
  replay.SaveTensors("replay.", &buffers);
  demos.SaveTensors("demo.", &buffers);
  const std::string buffer_bytes = nn::EncodeSafetensors(buffers);
  (*state)["warmup_rng"] = RngJson(warmup_rng);
  (*state)["sample_rng"] = RngJson(sample_rng);
  (*state)["learner_fnv1a"] = Hex(Fnv1a(learner_bytes));
  (*state)["buffers_fnv1a"] = Hex(Fnv1a(buffer_bytes));
  *files = {{"learner.safetensors", learner_bytes}, {"buffers.safetensors", buffer_bytes}};
}

void MasacAdapter::RestoreCheckpoint(const std::string& dir, const JsonView& v) {
  const std::string learner_bytes = ReadCheckedFile(dir, "learner.safetensors", v, "learner_fnv1a", std::size_t{4} << 30);
  const std::string buffer_bytes = ReadCheckedFile(dir, "buffers.safetensors", v, "buffers_fnv1a", std::size_t{16} << 30);
  const nn::SafetensorsContents learner_file = nn::DecodeSafetensors(learner_bytes, dir + "/learner.safetensors");
  CheckObsLayout(learner_file.metadata, learner.obs_layout(), dir + "/learner.safetensors");
  learner.LoadStateTensors(learner_file.tensors, dir + "/learner.safetensors");
  const nn::TensorMap buffers = nn::DecodeSafetensors(buffer_bytes, dir + "/buffers.safetensors").tensors;
  replay.LoadTensors(buffers, "replay.", dir + "/buffers.safetensors");
  demos.LoadTensors(buffers, "demo.", dir + "/buffers.safetensors");
  warmup_rng.set_state(RngFromJson(v["warmup_rng"]));
  sample_rng.set_state(RngFromJson(v["sample_rng"]));
}

}  // namespace coopnav::detail
