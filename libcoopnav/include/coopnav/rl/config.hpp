// MASAC hyper-parameters (SPEC S10, paper Table "Hyperparameter configuration") and the switch of
// every mechanism, for the ablations: MoE on/off (single head), behaviour cloning on/off, demo
// buffers on/off. data/configs/masac.json holds every default; ParseMasacConfig reads the object
// that sits under "rl" in a training config.
#pragma once

#include <string>

namespace coopnav {

// Who flies the training steps before rl.warmup_steps.
enum class WarmupPolicy : int {
  kRandom = 0,    // uniform actions (S10)
  kFollower = 1,  // the planner follower (task/policy.hpp; ours): its episodes fill the replay and,
                  // arrived together, the cooperative demonstration buffer, so graded BC starts
                  // from a planner's flights (a warm start by behaviour cloning)
};

struct MasacConfig {
  // ---- networks (S9) ----
  int window = 16;          // K, observations per actor input
  int hidden = 128;         // actor width (proj, LSTM, fc, gate hidden)
  int num_experts = 4;      // N_e
  bool moe = true;          // false: single head, no gate ("w/o MoE")
  int critic_hidden = 128;  // both hidden layers of each Q network

  // ---- training schedule (S10) ----
  int warmup_steps = 3000;         // T_warm: uniformly random actions before this many env steps
  WarmupPolicy warmup_policy = WarmupPolicy::kRandom;  // who flies the warm-up steps
  int update_interval = 50;        // T_update: env steps between update bursts
  int updates_per_interval = 50;   // gradient steps per burst (1 per env step on average)
  int batch_size = 128;            // replay minibatch
  float gamma = 0.99f;             // discount
  float tau = 0.001f;              // Polyak coefficient for the critic targets
  // Polyak coefficient of an averaged copy of each actor, updated after every actor step; when
  // > 0 the deterministic policy (evaluation, deployment) is the averaged actor, while training
  // still samples from the online one. 0 = off (the paper's). Ours: docs/rl.md.
  float actor_polyak = 0.0f;
  float actor_lr = 5e-5f;
  float critic_lr = 5e-5f;
  float alpha_lr = 2e-5f;          // per-agent entropy temperature
  float initial_alpha = 0.2f;      // alpha_i at start (log_alpha_i = log 0.2); not in the paper
  float target_entropy = -3.0f;    // -|A|
  float max_grad_norm = 0.0f;      // global-norm clipping for actor and critic; <= 0: off

  // ---- buffers (S10) ----
  int replay_capacity = 120000;    // team steps
  bool demo_buffers = true;        // false: no coop / individual demo buffers (and so no BC)
  int coop_capacity = 60000;       // M_coop, transitions (counting duplicate copies)
  int scenario_quota = 12000;      // M_maze, transitions per scenario inside M_coop (our choice)
  int pair_quota = 3000;           // M_pair, transitions per (scenario, pair) (our choice)
  int ind_capacity = 5000;         // M_ind, transitions per agent
  int tau_gap = 100;               // steps: max arrival gap for the coop buffer
  // Quality score of a coop trajectory (higher is better), our weights:
  //   score = -(gap_weight * gap + length_weight * length + collision_weight * collisions)
  float quality_gap_weight = 1.0f;
  float quality_length_weight = 0.1f;
  float quality_collision_weight = 50.0f;
  // "The best trajectories are stored more than once": a trajectory with no collision and an
  // arrival gap <= duplicate_gap_fraction * tau_gap is stored duplicate_copies times.
  float duplicate_gap_fraction = 0.25f;
  int duplicate_copies = 2;

  // ---- behaviour cloning (paper eq. BC loss) ----
  bool bc = true;
  int bc_batch_size = 128;         // samples per demo buffer per update
  float beta_min = 0.03f;
  float beta_max = 0.40f;
  float bc_lambda = 1.0f / 3.0f;   // weight of the individual term

  // ---- execution ----
  int threads = 1;                 // actor-update threads (1 or one per agent); results do not depend on it

  // Throws coopnav::Error naming the first bad field (`source` prefixes the message): each field
  // against the bounds of its field list (src/rl/config_json.hpp, the same as a config file's),
  // then the rules between fields.
  void Validate(const std::string& source = "MasacConfig") const;
};

// Parses the JSON object with MasacConfig's field names; missing fields keep their defaults,
// unknown keys and out-of-range values throw naming the file and JSON pointer.
MasacConfig ParseMasacConfig(const std::string& json_text, const std::string& source);
MasacConfig LoadMasacConfig(const std::string& path);
// Every field, as JSON text (written next to a run's outputs).
std::string MasacConfigToJson(const MasacConfig& config);

}  // namespace coopnav
