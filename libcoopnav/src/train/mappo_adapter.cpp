#include <cmath>

#include "coopnav/core/error.hpp"
#include "coopnav/obs/observation.hpp"
#include "train/checkpoint.hpp"
#include "train/learners.hpp"

namespace coopnav::detail {

MappoAdapter::MappoAdapter(const MappoTrainConfig& config, int num_agents, Rng& learner_rng, TrainLoop* loop)
    : learner(config.rl, num_agents, learner_rng),
      buffer(num_agents, 4096),
      config_(config),
      loop_(loop),
      acting_(this),
      obs_now_(num_agents, kObsDim),
      obs_next_(num_agents, kObsDim),
      active_(static_cast<std::size_t>(num_agents)) {
  const ObsLayout layout = ObservationLayout(config.task.obs);
  COOPNAV_THROW_UNLESS(layout.is_paper(), "MAPPO reads the paper's observation (its 21-entry view of S6); obs "
                                              << layout.Describe() << " adds blocks it has no view of (obs.guide, "
                                              << "obs.scan, obs.teammates: MASAC only)");
}

void MappoAdapter::Acting::Act(const MultiAgentObs& obs, Rng& /*rng: the learner's acting stream*/,
                               Eigen::MatrixX3d* actions) {
  owner_->learner.Act(obs, /*deterministic=*/false, &owner_->action_, &owner_->raw_, &owner_->log_prob_);
  *actions = owner_->action_.cast<double>();
}

void MappoAdapter::BeforeStep(const NavEnv& env, const MultiAgentObs& obs) {
  obs_now_ = obs.current;
  for (std::size_t i = 0; i < active_.size(); ++i) active_[i] = !env.state().arrived[i];
}

void MappoAdapter::AfterStep(const NavEnv& env, const StepResult& r) {
  obs_next_ = r.obs.current;
  MappoStep step;
  step.obs = &obs_now_;
  step.next_obs = &obs_next_;
  step.raw_action = &raw_;
  step.log_prob = &log_prob_;
  step.active = &active_;
  step.reward = static_cast<float>(r.reward);
  // As MASAC: terminal = all arrived or a terminating collision; the horizon is a truncation and
  // bootstraps from V(s_T).
  step.terminated = env.state().AllArrived() || (r.done && !env.state().truncated);
  step.end = r.done;
  buffer.Add(step);
}

void MappoAdapter::UpdateWhenDue(bool episode_end) {
  if (!episode_end || ++episodes_in_buffer_ < config_.rl.rollout_episodes) return;
  TrainCounters& c = loop_->counters;
  const MappoUpdateStats s = learner.Update(buffer);
  buffer.Clear();
  episodes_in_buffer_ = 0;
  ++c.updates;
  if (!s.nonfinite.empty()) {
    loop_->LogEvent({{"event", "nonfinite_update"}, {"episode", c.episode}, {"update", c.updates},
                     {"skipped", s.skipped}, {"what", s.nonfinite}});
    const int limit = config_.train.max_nonfinite_updates;
    COOPNAV_THROW_UNLESS(++nonfinite_ < limit, "training stopped: " << limit
                                                   << " non-finite MAPPO updates in a row at update " << c.updates
                                                   << " (train.max_nonfinite_updates); last: " << s.nonfinite);
  } else {
    nonfinite_ = 0;
  }
  last = s;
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

std::vector<LearnerColumn> MappoAdapter::LogColumns(const EpisodeRecord& /*record*/) {
  double log_std = 0.0;
  for (int a = 0; a < learner.num_actors(); ++a) log_std += learner.log_std(a).value.mean();
  log_std /= learner.num_actors();
  return {{"critic_loss", false, last.value_loss},   {"actor_loss", false, last.policy_loss},
          {"entropy", false, last.entropy},          {"approx_kl", false, last.approx_kl},
          {"clip_fraction", false, last.clip_fraction}, {"explained_variance", false, last.explained_variance},
          {"log_std", false, log_std}};
}

void MappoAdapter::AddCheckpoint(std::vector<std::pair<std::string, std::string>>* files, Json* state) {
  // An episode cut off by a stop request is not part of the state: a resumed run flies a fresh
  // episode under its number (as MASAC).
  buffer.DropUnfinishedEpisode();
  const nn::TensorMap learner_tensors = learner.StateTensors();
  // A non-finite network is never checkpointed: the last good checkpoint stays LATEST.
  RequireFinite(learner_tensors, loop_->run().dir(), "checkpoint", loop_->counters.episode);
  const std::string learner_bytes = nn::EncodeSafetensors(learner_tensors);
  nn::TensorMap rollout;
  buffer.SaveTensors("rollout.", &rollout);
  const std::string rollout_bytes = nn::EncodeSafetensors(rollout);
  (*state)["algorithm"] = "mappo";
  (*state)["episodes_in_rollout"] = episodes_in_buffer_;
  (*state)["nonfinite_in_a_row"] = nonfinite_;
  (*state)["last_update"] = UpdateStatsJson(last);
  (*state)["learner_fnv1a"] = Hex(Fnv1a(learner_bytes));
  (*state)["rollout_fnv1a"] = Hex(Fnv1a(rollout_bytes));
  *files = {{"learner.safetensors", learner_bytes}, {"rollout.safetensors", rollout_bytes}};
}

void MappoAdapter::RestoreCheckpoint(const std::string& dir, const JsonView& v) {
  const std::string source = dir + "/state.json";
  COOPNAV_THROW_UNLESS(v.Has("algorithm") && v["algorithm"].String() == "mappo",
                       source << ": not a MAPPO checkpoint (a MASAC run directory? its config.json says mappo)");
  const std::string learner_path = dir + "/learner.safetensors", rollout_path = dir + "/rollout.safetensors";
  const std::string learner_bytes = ReadCheckedFile(dir, "learner.safetensors", v, "learner_fnv1a", std::size_t{4} << 30);
  const std::string rollout_bytes = ReadCheckedFile(dir, "rollout.safetensors", v, "rollout_fnv1a", std::size_t{4} << 30);
  learner.LoadStateTensors(nn::DecodeSafetensors(learner_bytes, learner_path).tensors, learner_path);
  buffer.LoadTensors(nn::DecodeSafetensors(rollout_bytes, rollout_path).tensors, "rollout.", rollout_path);
  COOPNAV_THROW_UNLESS(buffer.complete(), rollout_path << ": the rollout ends inside an episode");
  episodes_in_buffer_ = static_cast<int>(v["episodes_in_rollout"].IntegerIn(0, config_.rl.rollout_episodes - 1));
  nonfinite_ = static_cast<int>(v["nonfinite_in_a_row"].IntegerIn(0, INT32_MAX));
  last = UpdateStatsFromJson(v["last_update"]);
}

}  // namespace coopnav::detail
