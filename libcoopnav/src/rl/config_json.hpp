// The field lists of the learners' configs (core/json_archive.hpp), for loaders that embed them
// ("rl": {...}). The rules between fields (CheckRules) run after reading; a config built in code
// gets both, its fields against these bounds and the rules, from its Validate().
#pragma once

#include "coopnav/rl/config.hpp"
#include "coopnav/rl/mappo.hpp"
#include "core/json_archive.hpp"

namespace coopnav::detail {

inline constexpr double kBigHyperparameter = 1e6;

// The rules between a learner config's fields and the open bounds a list cannot state (config.cpp).
void CheckRules(const MasacConfig& c, const std::string& source);
void CheckRules(const MappoConfig& c, const std::string& source);

template <typename Archive>
void Serialize(Archive* a, MasacConfig* c) {
  constexpr double kBig = kBigHyperparameter;
  a->Visit("window", &c->window, 1, 1024, "K, observations per actor input");
  a->Visit("hidden", &c->hidden, 1, 65536, "actor width (proj, LSTM, fc, gate hidden)");
  a->Visit("num_experts", &c->num_experts, 1, 64, "N_e");
  a->Visit("moe", &c->moe, "mixture of experts; false: single head, no gate");
  a->Visit("critic_hidden", &c->critic_hidden, 1, 65536, "both hidden layers of each Q network");
  a->Visit("warmup_steps", &c->warmup_steps, 0, 1000000000, "T_warm, env steps of warm-up actions");
  a->VisitEnum("warmup_policy", &c->warmup_policy,
               EnumNames<WarmupPolicy>{{"random", WarmupPolicy::kRandom}, {"follower", WarmupPolicy::kFollower}},
               "who flies the warm-up steps: uniform actions, or the planner follower");
  a->Visit("update_interval", &c->update_interval, 1, 1000000, "T_update, env steps between update bursts");
  a->Visit("updates_per_interval", &c->updates_per_interval, 0, 1000000, "gradient steps per burst");
  a->Visit("batch_size", &c->batch_size, 1, 1000000, "replay minibatch");
  a->Visit("gamma", &c->gamma, 0, 1, "discount");
  a->Visit("tau", &c->tau, 0, 1, "Polyak coefficient of the critic targets");
  a->Visit("actor_polyak", &c->actor_polyak, 0, 1, "Polyak coefficient of the averaged actor; 0 = off");
  a->Visit("actor_lr", &c->actor_lr, 0, 1, "actor learning rate");
  a->Visit("critic_lr", &c->critic_lr, 0, 1, "critic learning rate");
  a->Visit("alpha_lr", &c->alpha_lr, 0, 1, "entropy temperature learning rate");
  a->Visit("initial_alpha", &c->initial_alpha, 1e-8, kBig, "alpha_i at start");
  a->Visit("target_entropy", &c->target_entropy, -kBig, kBig, "-|A|");
  a->Visit("max_grad_norm", &c->max_grad_norm, -kBig, kBig, "global-norm clipping; <= 0: off");
  a->Visit("replay_capacity", &c->replay_capacity, 1, 1000000000, "team steps");
  a->Visit("demo_buffers", &c->demo_buffers, "coop and individual demo buffers (and so BC)");
  a->Visit("coop_capacity", &c->coop_capacity, 1, 1000000000, "M_coop, transitions");
  a->Visit("scenario_quota", &c->scenario_quota, 1, 1000000000, "M_maze, transitions per scenario in M_coop");
  a->Visit("pair_quota", &c->pair_quota, 1, 1000000000, "M_pair, transitions per (scenario, pair)");
  a->Visit("ind_capacity", &c->ind_capacity, 1, 1000000000, "M_ind, transitions per agent");
  a->Visit("tau_gap", &c->tau_gap, 0, 1000000000, "steps, max arrival gap for the coop buffer");
  a->Visit("quality_gap_weight", &c->quality_gap_weight, 0, kBig, "coop trajectory score: arrival gap");
  a->Visit("quality_length_weight", &c->quality_length_weight, 0, kBig, "coop trajectory score: length");
  a->Visit("quality_collision_weight", &c->quality_collision_weight, 0, kBig, "coop trajectory score: collisions");
  a->Visit("duplicate_gap_fraction", &c->duplicate_gap_fraction, 0, 1, "share of tau_gap for duplicate copies");
  a->Visit("duplicate_copies", &c->duplicate_copies, 1, 16, "copies of the best trajectories");
  a->Visit("bc", &c->bc, "behaviour cloning");
  a->Visit("bc_batch_size", &c->bc_batch_size, 1, 1000000, "samples per demo buffer per update");
  a->Visit("beta_min", &c->beta_min, 0, kBig, "BC weight floor");
  a->Visit("beta_max", &c->beta_max, 0, kBig, "BC weight ceiling");
  a->Visit("bc_lambda", &c->bc_lambda, 0, kBig, "weight of the individual BC term");
  a->Visit("threads", &c->threads, 1, 256, "actor-update threads");
  a->Rule([c](const JsonView& view) { CheckRules(*c, view.Where()); });
}

template <typename Archive>
void Serialize(Archive* a, MappoConfig* c) {
  constexpr double kBig = kBigHyperparameter;
  a->Visit("hidden", &c->hidden, 1, 65536, "width of both hidden layers of each actor MLP");
  a->Visit("critic_hidden", &c->critic_hidden, 1, 65536, "width of both hidden layers of the value MLP");
  a->Visit("shared_actor", &c->shared_actor, "one actor for all agents (parameter sharing)");
  a->Visit("initial_log_std", &c->initial_log_std, -20, 5, "log sigma at start");
  a->Visit("log_std_min", &c->log_std_min, -20, 5, "lower clamp of log sigma");
  a->Visit("log_std_max", &c->log_std_max, -20, 5, "upper clamp of log sigma");
  a->Visit("recurrent", &c->recurrent, "LSTM actor and critic over the K-window");
  a->Visit("window", &c->window, 1, 4096, "K, observations of each recurrent input");
  a->Visit("rollout_episodes", &c->rollout_episodes, 1, 100000, "team episodes collected per update");
  a->Visit("epochs", &c->epochs, 1, 10000, "passes over the rollout per update");
  a->Visit("num_minibatches", &c->num_minibatches, 1, 100000, "minibatches per epoch");
  a->Visit("chunk_length", &c->chunk_length, 1, 100000, "recurrent only: steps per chunk");
  a->Visit("gamma", &c->gamma, 0, 1, "discount");
  a->Visit("gae_lambda", &c->gae_lambda, 0, 1, "GAE lambda");
  a->Visit("clip_ratio", &c->clip_ratio, 0, 1, "c of the clipped surrogate, in (0, 1)");
  a->Visit("value_clip", &c->value_clip, -kBig, kBig, "c_v of value clipping; <= 0: off");
  a->Visit("entropy_coef", &c->entropy_coef, -kBig, kBig, "entropy bonus weight");
  a->Visit("value_coef", &c->value_coef, 0, kBig, "weight of the value loss");
  a->Visit("reward_scale", &c->reward_scale, 0, kBig, "rewards are multiplied by this before GAE (> 0)");
  a->Visit("value_norm", &c->value_norm, "normalise the value targets (ValueNorm)");
  a->Visit("normalize_advantages", &c->normalize_advantages, "normalise advantages over the rollout");
  a->Visit("actor_lr", &c->actor_lr, 0, 1, "actor learning rate (> 0)");
  a->Visit("critic_lr", &c->critic_lr, 0, 1, "critic learning rate (> 0)");
  a->Visit("max_grad_norm", &c->max_grad_norm, -kBig, kBig, "global L2 norm per network; <= 0: off");
  a->Rule([c](const JsonView& view) { CheckRules(*c, view.Where()); });
}

}  // namespace coopnav::detail
