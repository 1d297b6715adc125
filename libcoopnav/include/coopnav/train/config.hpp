// A training run's whole configuration: one JSON file (data/configs/paper.json, quick.json) with
// one section per module. Every run writes its resolved config next to its outputs.
//   {"seed": 1, "episodes": 3000, "sim": {...}, "obs": {...}, "reward": {...},
//    "intervention": {...}, "rl": {...}, "curriculum": {...}, "eval": {...}, "train": {...}}
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "coopnav/env/config.hpp"
#include "coopnav/rl/config.hpp"
#include "coopnav/task/config.hpp"
#include "coopnav/train/curriculum.hpp"

namespace coopnav {

// How the curriculum's evaluations fly (their episode count is curriculum.eval_episodes).
struct EvalConfig {
  bool intervention = true;   // the intervention is part of the deployed system (S8)
  bool deterministic = true;  // tanh(mu)
};

// The training loop's settings both algorithms have (MAPPO's "train" section is exactly this).
struct LoopConfig {
  int checkpoint_interval = 50;   // episodes between checkpoints (also one at the end of a run)
  int log_window = 20;            // training episodes in the "recent eta/xi" of the log
  int max_nonfinite_updates = 5;  // consecutive skipped (non-finite) updates before stopping
  // Training (and pre-fill) episodes are truncated after this many steps (0 = the scenario's
  // horizon, or sim.max_steps); evaluations keep the full horizon. A budget setting
  // (docs/experiments.md), off by default.
  int max_episode_steps = 0;
  std::vector<std::string> final_eval = {};  // scenarios evaluated zero-shot when training ends
};

// MASAC's "train" section: the shared settings and its own.
struct TrainLoopConfig : LoopConfig {
  bool trace_params = false;  // append "update,fnv1a" of every learner tensor to param_trace.csv after each update
  // Training episodes (and pre-fill) end at the first collision, a terminal transition in the
  // replay; evaluations keep sim.terminate_on_collision (S2: false). A deviation from S2 for
  // training only, off by default (notebook/notebook.md).
  bool terminate_on_collision = false;
  // At every passed evaluation the learner (the policy that passed) is saved to
  // passes/<stage>-episode-<N>.safetensors (~2 MB), so the policy of each pass survives the
  // pruning of checkpoints; `coopnav-eval --checkpoint` reads it (the config is one level up).
  bool keep_pass_policies = true;
};

struct TrainConfig {
  std::uint64_t seed = 1;
  int episodes = 3000;  // training episode budget (prefill and evaluation episodes not counted)
  SimConfig sim;
  TaskConfig task;
  MasacConfig rl;
  CurriculumConfig curriculum;
  EvalConfig eval;
  TrainLoopConfig train;
};

// A training config file (MASAC or MAPPO) as the trainers read it. A file may name another as
// its "base" (a path relative to the file's own directory): the text is then the base, resolved
// the same way, merge-patched (RFC 7386: objects merge, null deletes a key) with the file minus
// "base". Chains of up to kMaxConfigBases; a cycle, a missing base or a non-string "base" is an
// error naming the file. `source` names the file and its bases, for messages.
inline constexpr int kMaxConfigBases = 8;
struct ConfigFile {
  std::string text;
  std::string source;
};
ConfigFile ReadTrainConfigFile(const std::string& path);

TrainConfig ParseTrainConfig(const std::string& json_text, const std::string& source);
TrainConfig LoadTrainConfig(const std::string& path);  // ReadTrainConfigFile + ParseTrainConfig
// The resolved config (every field), as pretty-printed JSON; ParseTrainConfig reads it back.
std::string TrainConfigToJson(const TrainConfig& config);

}  // namespace coopnav
