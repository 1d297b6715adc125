#include "coopnav/train/config.hpp"

#include <algorithm>
#include <filesystem>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/env/scenario.hpp"
#include "core/json.hpp"
#include "env/config_json.hpp"
#include "rl/config_json.hpp"
#include "task/config_json.hpp"

namespace coopnav {
namespace {

using detail::FieldReader;
using detail::Json;
using detail::JsonView;

std::vector<std::string> ReadStrings(const JsonView& v) {
  v.ExpectArray();
  std::vector<std::string> out;
  for (std::size_t i = 0; i < v.Size(); ++i) out.push_back(v[i].String());
  return out;
}

void ReadCurriculum(const JsonView& v, CurriculumConfig* c) {
  FieldReader r(v);
  if (r.Has("stages")) {
    c->stages = ReadStrings(v["stages"]);
    if (c->stages.empty()) v["stages"].Fail("expected at least one stage");
  }
  r.Integer("eval_interval", &c->eval_interval, 1, 1000000);
  r.Integer("eval_episodes", &c->eval_episodes, 1, 100000);
  r.Number("p_hist", &c->p_hist, 0.0, 1.0);
  r.Integer("prefill_episodes", &c->prefill_episodes, 0, 100000);
  r.Bool("safety_condition", &c->safety_condition);
  r.Bool("retrospective", &c->retrospective);
  if (r.Has("reinstate")) {
    c->reinstate = v["reinstate"].StringOneOf({"in_order", "end"}) == "end" ? CurriculumConfig::Reinstate::kEnd
                                                                          : CurriculumConfig::Reinstate::kInOrder;
  }
  r.Number("lr_decay", &c->lr_decay, 1e-6, 1.0);
  r.Number("lr_min_scale", &c->lr_min_scale, 1e-6, 1.0);
  if (r.Has("variety")) {
    c->variety = ReadStrings(v["variety"]);
    // The pool syntax now (the mazes themselves are generated or loaded when the trainer starts).
    for (std::size_t i = 0; i < c->variety.size(); ++i) {
      try {
        ExpandScenarioPool(c->variety[i]);
      } catch (const Error& e) {
        v["variety"][i].Fail(e.what());
      }
    }
  }
  r.Number("variety_share", &c->variety_share, 0.0, 1.0);
  r.Finish();
}

void ReadEval(const JsonView& v, EvalConfig* c) {
  FieldReader r(v);
  r.Bool("intervention", &c->intervention);
  r.Bool("deterministic", &c->deterministic);
  r.Finish();
}

void ReadLoop(const JsonView& v, TrainLoopConfig* c) {
  FieldReader r(v);
  r.Integer("checkpoint_interval", &c->checkpoint_interval, 1, 1000000);
  r.Integer("log_window", &c->log_window, 1, 100000);
  r.Integer("max_nonfinite_updates", &c->max_nonfinite_updates, 1, 1000000);
  r.Bool("trace_params", &c->trace_params);
  r.Bool("terminate_on_collision", &c->terminate_on_collision);
  r.Integer("max_episode_steps", &c->max_episode_steps, 0, 1000000);
  r.Bool("keep_pass_policies", &c->keep_pass_policies);
  if (r.Has("final_eval")) c->final_eval = ReadStrings(v["final_eval"]);
  r.Finish();
}

}  // namespace

TrainConfig ParseTrainConfig(const std::string& json_text, const std::string& source) {
  const Json root = detail::ParseJsonStrict(json_text, source);
  const JsonView view(root, source);
  TrainConfig c;
  FieldReader r(view);
  if (r.Has("seed")) c.seed = static_cast<std::uint64_t>(view["seed"].IntegerIn(0, INT64_MAX));
  r.Integer("episodes", &c.episodes, 1, 100000000);
  if (r.Has("sim")) detail::ReadSimConfig(view["sim"], &c.sim);
  if (r.Has("obs")) detail::ReadObsConfig(view["obs"], &c.task.obs);
  if (r.Has("reward")) detail::ReadRewardConfig(view["reward"], &c.task.reward);
  if (r.Has("intervention")) detail::ReadInterventionConfig(view["intervention"], &c.task.intervention);
  if (r.Has("safety")) detail::ReadSafetyConfig(view["safety"], &c.task.safety);
  if (r.Has("rl")) detail::ReadMasacConfig(view["rl"], &c.rl);
  if (r.Has("curriculum")) ReadCurriculum(view["curriculum"], &c.curriculum);
  if (r.Has("eval")) ReadEval(view["eval"], &c.eval);
  if (r.Has("train")) ReadLoop(view["train"], &c.train);
  r.Has("description");  // free text, ignored
  if (r.Has("algorithm")) view["algorithm"].StringOneOf({"masac"});  // "mappo" configs go to MappoTrainer
  r.Finish();
  if (c.task.obs.history != c.rl.window) {
    view["rl"].Fail("window (" + std::to_string(c.rl.window) + ") must equal obs.history (" +
                    std::to_string(c.task.obs.history) + ")");
  }
  return c;
}

ConfigFile ReadTrainConfigFile(const std::string& path) {
  namespace fs = std::filesystem;
  std::vector<Json> layers;          // the file first, its base last
  std::vector<std::string> names;    // as written (for messages)
  std::vector<fs::path> canonical;   // for cycle detection
  std::string current = path;
  for (;;) {
    // A base's messages name the chain down from the file the user passed:
    //   common/root.json (base of common/mid.json, base of trial.json): /rl/hidden: ...
    std::string label = current;
    for (std::size_t i = names.size(); i-- > 0;) label += (i + 1 == names.size() ? " (base of " : ", base of ") + names[i];
    if (!names.empty()) label += ")";
    std::string text;
    try {
      text = ReadFile(current);
    } catch (const Error& e) {
      if (names.empty()) throw;
      throw Error(label + ": " + e.what());
    }
    Json doc = detail::ParseJsonStrict(text, label);
    const JsonView view(doc, label);
    view.ExpectObject();
    canonical.push_back(fs::weakly_canonical(current));
    names.push_back(current);
    if (!view.Has("base")) {
      layers.push_back(std::move(doc));
      break;
    }
    const std::string base = view["base"].String();
    if (base.empty()) view["base"].Fail("expected the path of a config file, got \"\"");
    const fs::path next = fs::path(base).is_absolute() ? fs::path(base) : (fs::path(current).parent_path() / base).lexically_normal();
    if (fs::is_directory(next)) view["base"].Fail("'" + base + "' is a directory, not a config file (" + next.string() + ")");
    if (!fs::is_regular_file(next)) view["base"].Fail("'" + base + "': no such file (" + next.string() + ")");
    if (std::find(canonical.begin(), canonical.end(), fs::weakly_canonical(next)) != canonical.end()) {
      view["base"].Fail("'" + base + "' is already in this file's chain of bases (a cycle)");
    }
    if (static_cast<int>(layers.size()) >= kMaxConfigBases) {
      view["base"].Fail("more than " + std::to_string(kMaxConfigBases) + " levels of base configs");
    }
    doc.erase("base");
    layers.push_back(std::move(doc));
    current = next.string();
  }
  Json merged = std::move(layers.back());
  for (std::size_t i = layers.size() - 1; i-- > 0;) merged.merge_patch(layers[i]);
  ConfigFile out{merged.dump(2) + "\n", path};
  for (std::size_t i = 1; i < names.size(); ++i) out.source += (i == 1 ? " (base " : ", base ") + names[i];
  if (names.size() > 1) out.source += ")";
  return out;
}

TrainConfig LoadTrainConfig(const std::string& path) {
  const ConfigFile f = ReadTrainConfigFile(path);
  return ParseTrainConfig(f.text, f.source);
}

std::string TrainConfigToJson(const TrainConfig& c) {
  Json j = Json::object();
  j["seed"] = c.seed;
  j["episodes"] = c.episodes;
  j["sim"] = detail::SimConfigJson(c.sim);
  j["obs"] = detail::ObsConfigJson(c.task.obs);
  j["reward"] = detail::RewardConfigJson(c.task.reward);
  j["intervention"] = detail::InterventionConfigJson(c.task.intervention);
  j["safety"] = detail::SafetyConfigJson(c.task.safety);
  j["rl"] = Json::parse(MasacConfigToJson(c.rl));
  j["curriculum"] = {{"stages", c.curriculum.stages},
                     {"eval_interval", c.curriculum.eval_interval},
                     {"eval_episodes", c.curriculum.eval_episodes},
                     {"p_hist", c.curriculum.p_hist},
                     {"prefill_episodes", c.curriculum.prefill_episodes},
                     {"safety_condition", c.curriculum.safety_condition},
                     {"retrospective", c.curriculum.retrospective},
                     {"reinstate", c.curriculum.reinstate == CurriculumConfig::Reinstate::kEnd ? "end" : "in_order"},
                     {"lr_decay", c.curriculum.lr_decay},
                     {"lr_min_scale", c.curriculum.lr_min_scale},
                     {"variety", c.curriculum.variety},
                     {"variety_share", c.curriculum.variety_share}};
  j["eval"] = {{"intervention", c.eval.intervention}, {"deterministic", c.eval.deterministic}};
  j["train"] = {{"checkpoint_interval", c.train.checkpoint_interval},
                {"log_window", c.train.log_window},
                {"max_nonfinite_updates", c.train.max_nonfinite_updates},
                {"trace_params", c.train.trace_params},
                {"terminate_on_collision", c.train.terminate_on_collision},
                {"max_episode_steps", c.train.max_episode_steps},
                {"keep_pass_policies", c.train.keep_pass_policies},
                {"final_eval", c.train.final_eval}};
  return j.dump(2) + "\n";
}

}  // namespace coopnav
