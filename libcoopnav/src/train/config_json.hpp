// The training configs' field lists (core/json_archive.hpp) and the readers of a whole training
// config file, for the code that already holds its parsed JSON (one parse per file).
#pragma once

#include <string>

#include "coopnav/env/scenario.hpp"
#include "coopnav/train/config.hpp"
#include "coopnav/train/mappo_trainer.hpp"
#include "core/json_archive.hpp"
#include "env/config_json.hpp"
#include "rl/config_json.hpp"
#include "task/config_json.hpp"

namespace coopnav::detail {

// The pool syntax of a variety entry, checked when the config is read (the mazes themselves are
// generated or loaded when the trainer starts).
inline void CheckScenarioPool(const std::string& name) { ExpandScenarioPool(name); }

template <typename Archive>
void Serialize(Archive* a, CurriculumConfig* c) {
  a->VisitList("stages", &c->stages, "the curriculum's scenarios, in order", "expected at least one stage");
  a->Visit("eval_interval", &c->eval_interval, 1, 1000000, "T_eval, episodes between evaluations");
  a->Visit("eval_episodes", &c->eval_episodes, 1, 100000, "episodes per evaluation");
  a->Visit("p_hist", &c->p_hist, 0.0, 1.0, "probability that an episode replays a mastered stage");
  a->Visit("prefill_episodes", &c->prefill_episodes, 0, 100000, "K_prefill, episodes per mastered stage");
  a->Visit("safety_condition", &c->safety_condition, "require xi <= tau_xi as well as eta >= tau_eta");
  a->Visit("retrospective", &c->retrospective, "re-evaluate mastered stages after each advance");
  a->VisitEnum("reinstate", &c->reinstate,
               EnumNames<CurriculumConfig::Reinstate>{{"in_order", CurriculumConfig::Reinstate::kInOrder},
                                                      {"end", CurriculumConfig::Reinstate::kEnd}},
               "where a stage that fails its retrospective goes back into the queue");
  a->Visit("lr_decay", &c->lr_decay, 1e-6, 1.0, "learning-rate factor per passed evaluation");
  a->Visit("lr_min_scale", &c->lr_min_scale, 1e-6, 1.0, "floor of the learning-rate scale");
  a->VisitList("variety", &c->variety, "scenario pools of the training variety", nullptr, &CheckScenarioPool);
  a->Visit("variety_share", &c->variety_share, 0.0, 1.0, "probability that an episode flies a variety scenario");
}

template <typename Archive>
void Serialize(Archive* a, EvalConfig* c) {
  a->Visit("intervention", &c->intervention, "evaluations fly with the intervention (S8)");
  a->Visit("deterministic", &c->deterministic, "evaluations act with tanh(mu)");
}

template <typename Archive>
void Serialize(Archive* a, LoopConfig* c) {
  a->Visit("checkpoint_interval", &c->checkpoint_interval, 1, 1000000, "episodes between checkpoints");
  a->Visit("log_window", &c->log_window, 1, 100000, "training episodes in the recent eta/xi of the log");
  a->Visit("max_nonfinite_updates", &c->max_nonfinite_updates, 1, 1000000, "skipped updates in a row before stopping");
  a->Visit("max_episode_steps", &c->max_episode_steps, 0, 1000000, "steps, training episodes' horizon; 0 = full");
  a->VisitList("final_eval", &c->final_eval, "scenarios evaluated zero-shot when training ends");
}

template <typename Archive>
void Serialize(Archive* a, TrainLoopConfig* c) {
  Serialize(a, static_cast<LoopConfig*>(c));
  a->Visit("trace_params", &c->trace_params, "append every learner tensor's hash to param_trace.csv");
  a->Visit("terminate_on_collision", &c->terminate_on_collision, "training episodes end at the first collision");
  a->Visit("keep_pass_policies", &c->keep_pass_policies, "save the learner at every passed evaluation");
}

// The fields both training configs have, with the algorithm's own section(s) (`own`) after "rl".
// The file's "obs", "reward", "intervention" and "safety" sections are the config's task.
template <typename Archive, typename Config, typename Own>
void SerializeTrainConfig(Archive* a, Config* c, const char* algorithm, const Own& own) {
  a->Visit("seed", &c->seed, 0, INT64_MAX, "seed of the run");
  a->Visit("episodes", &c->episodes, 1, 100000000, "training episode budget");
  a->VisitSection("sim", &c->sim, "the simulator");
  Serialize(a, &c->task);
  a->VisitSection("rl", &c->rl, algorithm);
  own();
  a->VisitSection("eval", &c->eval, "the evaluations");
  a->VisitSection("train", &c->train, "the training loop");
  a->Ignore("description", "free text");
}

// The rule between sections: the actor's window is the observation history (where `tied` says
// it must be; `what` ends the message).
template <typename Archive, typename Config>
void WindowIsHistory(Archive* a, Config* c, bool (*tied)(const Config&), const char* what) {
  a->Rule([c, tied, what](const JsonView& view) {
    if (tied(*c) && c->rl.window != c->task.obs.history) {
      view["rl"].Fail("window (" + std::to_string(c->rl.window) + ") must equal obs.history (" +
                      std::to_string(c->task.obs.history) + ")" + what);
    }
  });
}

template <typename Archive>
void Serialize(Archive* a, TrainConfig* c) {
  SerializeTrainConfig(a, c, "MASAC", [&] { a->VisitSection("curriculum", &c->curriculum, "the curriculum (S11)"); });
  WindowIsHistory<Archive, TrainConfig>(a, c, [](const TrainConfig&) { return true; }, "");
}

template <typename Archive>
void Serialize(Archive* a, MappoEvalConfig* c) {
  a->Visit("interval", &c->interval, 1, 100000000, "training episodes between evaluations");
  a->Visit("episodes", &c->episodes, 1, 100000, "episodes per scenario and evaluation");
  a->Visit("intervention", &c->intervention, "evaluations fly with the intervention");
  a->Visit("deterministic", &c->deterministic, "evaluations act with tanh(mu)");
}

template <typename Archive>
void Serialize(Archive* a, MappoTrainConfig* c) {
  SerializeTrainConfig(a, c, "MAPPO", [&] {
    a->VisitList("scenarios", &c->scenarios, "training scenarios, drawn uniformly", "expected at least one scenario");
  });
  WindowIsHistory<Archive, MappoTrainConfig>(a, c, [](const MappoTrainConfig& m) { return m.rl.recurrent; },
                                             " for the recurrent actor");
}

// A whole training config file, parsed once: the merge of its chain of "base" files
// (ReadTrainConfigFile) and the source string naming them.
struct TrainConfigJson {
  Json json;
  std::string source;
};
TrainConfigJson ReadTrainConfigJson(const std::string& path);

// The readers of a parsed training config: ReadConfig with the "algorithm" key.
void ReadTrainConfig(const JsonView& view, TrainConfig* out);
void ReadTrainConfig(const JsonView& view, MappoTrainConfig* out);

}  // namespace coopnav::detail
