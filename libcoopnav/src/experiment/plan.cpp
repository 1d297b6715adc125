#include "coopnav/experiment/plan.hpp"

#include <filesystem>
#include <set>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/env/scenario.hpp"
#include "core/json.hpp"
#include "env/scenario_json.hpp"
#include "train/algorithms.hpp"
#include "train/config_json.hpp"

namespace coopnav {
namespace {

namespace fs = std::filesystem;
using detail::FieldReader;
using detail::Json;
using detail::JsonView;

std::vector<std::string> ReadNames(const JsonView& v) {
  v.ExpectArray();
  if (v.Size() == 0) v.Fail("expected a non-empty list");
  std::vector<std::string> out;
  std::set<std::string> seen;
  for (std::size_t i = 0; i < v.Size(); ++i) {
    std::string s = v[i].String();
    if (!seen.insert(s).second) v[i].Fail("duplicate entry '" + s + "'");
    out.push_back(std::move(s));
  }
  return out;
}

bool ValidName(const std::string& s) {
  if (s.empty() || s.size() > 64 || s == "." || s == "..") return false;
  for (char c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
                    c == '+' || c == '.';
    if (!ok) return false;
  }
  return true;
}

std::string ReadPatch(const JsonView& v) {
  v.ExpectObject();
  return v.json().dump();
}

// The variant's config file merge-patched by the plan and the variant, with the plan's budget and
// training scenarios, and the trainers' own zero-shot evaluations off.
void ResolveConfig(const ExperimentPlan& plan, const JsonView& where, PlanVariant* v) {
  const std::string path = v->config_path;
  if (!fs::is_regular_file(path)) where["config"].Fail("'" + v->config + "': no such file (" + path + ")");
  detail::TrainConfigJson file = detail::ReadTrainConfigJson(path);
  const detail::Algorithm& algorithm = detail::AlgorithmOfConfig(JsonView(file.json, file.source));
  v->algorithm = algorithm.name;
  Json config = std::move(file.json);
  const auto plan_patch = plan.overrides_json.find(v->algorithm);
  if (plan_patch != plan.overrides_json.end()) config.merge_patch(Json::parse(plan_patch->second));
  config.merge_patch(Json::parse(v->overrides_json));
  config["episodes"] = plan.episodes;
  // The plan's training scenarios where the algorithm's configs list them.
  Json* scenarios_section = &config;
  if (algorithm.scenarios_section != nullptr) {
    Json& section = config[algorithm.scenarios_section];
    if (!section.is_object()) section = Json::object();
    scenarios_section = &section;
  }
  (*scenarios_section)[algorithm.scenarios_key] = plan.train_scenarios;
  if (!config.contains("train") || !config["train"].is_object()) config["train"] = Json::object();
  config["train"]["final_eval"] = Json::array();
  v->config_json = config.dump(2) + "\n";
  // Parse it now, so that a bad override is reported before any cell runs.
  const std::string source = plan.source + ": variant '" + v->name + "' (" + v->config + " + plan overrides)";
  algorithm.check_config(JsonView(config, source));
}

}  // namespace

ExperimentPlan ParsePlan(const std::string& json_text, const std::string& source) {
  const Json root = detail::ParseJsonStrict(json_text, source);
  const JsonView view(root, source);
  view.ExpectObject();
  ExperimentPlan plan;
  plan.source = source;
  FieldReader r(view);
  r.String("description", &plan.description);
  {
    const JsonView seeds = r.Required("seeds");
    seeds.ExpectArray();
    if (seeds.Size() == 0) seeds.Fail("expected at least one seed");
    std::set<std::uint64_t> seen;
    for (std::size_t i = 0; i < seeds.Size(); ++i) {
      const auto s = static_cast<std::uint64_t>(seeds[i].IntegerIn(0, std::int64_t{1} << 53));
      if (!seen.insert(s).second) seeds[i].Fail("duplicate seed " + std::to_string(s));
      plan.seeds.push_back(s);
    }
  }
  plan.episodes = static_cast<int>(r.Required("episodes").IntegerIn(1, 100000000));
  plan.train_scenarios = ReadNames(r.Required("train_scenarios"));
  for (std::size_t i = 0; i < plan.train_scenarios.size(); ++i) detail::LoadNamedScenario(view["train_scenarios"][i], /*pools=*/false);
  {
    const JsonView eval = r.Required("eval");
    FieldReader e(eval);
    plan.eval_scenarios = ReadNames(e.Required("scenarios"));
    for (std::size_t i = 0; i < plan.eval_scenarios.size(); ++i) detail::LoadNamedScenario(eval["scenarios"][i], /*pools=*/true);
    e.Integer("episodes", &plan.eval_episodes, 1, 1000000);
    e.Finish();
  }
  if (r.Has("overrides")) {
    const JsonView o = view["overrides"];
    FieldReader orr(o);
    for (const detail::Algorithm& a : detail::Algorithms())
      if (orr.Has(a.name)) plan.overrides_json[a.name] = ReadPatch(o[a.name]);
    orr.Finish();
  }
  const JsonView variants = r.Required("variants");
  r.Finish();
  variants.ExpectArray();
  if (variants.Size() == 0) variants.Fail("expected at least one variant");
  const fs::path plan_dir = fs::path(source).parent_path();
  std::set<std::string> names;
  for (std::size_t i = 0; i < variants.Size(); ++i) {
    const JsonView vv = variants[i];
    vv.ExpectObject();
    PlanVariant v;
    FieldReader f(vv);
    v.name = f.Required("name").String();
    if (!ValidName(v.name)) vv["name"].Fail("'" + v.name + "': expected letters, digits, '_', '-', '+' or '.' (it names a directory)");
    if (!names.insert(v.name).second) vv["name"].Fail("duplicate variant name '" + v.name + "'");
    v.label = v.name;
    f.String("label", &v.label);
    for (const auto& k : PaperRowKeys()) {
      if (k == v.name) v.paper = k;
    }
    if (f.Has("paper")) {
      const JsonView p = vv["paper"];
      v.paper = p.json().is_null() ? std::string() : p.StringOneOf(PaperRowKeys());
    }
    const bool has_config = f.Has("config"), has_scripted = f.Has("scripted");
    if (has_config == has_scripted) vv.Fail("expected exactly one of \"config\" (a training config) or \"scripted\"");
    if (has_scripted) {
      v.scripted = vv["scripted"].StringOneOf({"random", "greedy", "greedy+intervention", "greedy+intervention+safety"});
      if (f.Has("overrides")) vv["overrides"].Fail("a scripted variant takes no config overrides");
    } else {
      v.config = vv["config"].String();
      v.config_path = fs::path(v.config).is_absolute() ? v.config : (plan_dir / v.config).lexically_normal().string();
      if (f.Has("overrides")) v.overrides_json = ReadPatch(vv["overrides"]);
    }
    f.Finish();
    if (v.trained()) ResolveConfig(plan, vv, &v);
    plan.variants.push_back(std::move(v));
  }
  return plan;
}

ExperimentPlan LoadPlan(const std::string& path) { return ParsePlan(ReadFile(path), path); }

std::vector<PlanCell> PlanCells(const ExperimentPlan& plan) {
  std::vector<PlanCell> cells;
  for (std::size_t v = 0; v < plan.variants.size(); ++v) {
    for (std::uint64_t seed : plan.seeds) {
      PlanCell c;
      c.index = static_cast<int>(cells.size());
      c.variant = static_cast<int>(v);
      c.seed = seed;
      c.dir = "cells/" + plan.variants[v].name + "/seed-" + std::to_string(seed);
      cells.push_back(std::move(c));
    }
  }
  return cells;
}

std::string CellTrainConfigJson(const ExperimentPlan& plan, const PlanCell& cell) {
  const PlanVariant& v = plan.variants.at(static_cast<std::size_t>(cell.variant));
  COOPNAV_THROW_UNLESS(v.trained(), "variant '" << v.name << "' is scripted: no training config");
  Json config = Json::parse(v.config_json);
  config["seed"] = cell.seed;
  return config.dump(2) + "\n";
}

std::uint64_t CellEvalSeed(const PlanCell& cell) { return cell.seed * 7919ULL + 1; }

std::string CellSpecJson(const ExperimentPlan& plan, const PlanCell& cell) {
  const PlanVariant& v = plan.variants.at(static_cast<std::size_t>(cell.variant));
  Json j = Json::object();
  j["variant"] = v.name;
  j["seed"] = cell.seed;
  j["scripted"] = v.scripted.empty() ? Json(nullptr) : Json(v.scripted);
  j["config"] = v.trained() ? Json::parse(CellTrainConfigJson(plan, cell)) : Json(nullptr);
  j["eval"] = {{"scenarios", plan.eval_scenarios}, {"episodes", plan.eval_episodes}, {"seed", CellEvalSeed(cell)}};
  return j.dump(2) + "\n";
}

}  // namespace coopnav
