// Experiment plans (docs/experiments.md): which variants to train, with which seeds and budget, on which
// training scenarios, and where to evaluate them. One JSON file (data/experiments/*.json):
//   {"description": "...",
//    "seeds": [1, 2, 3],
//    "episodes": 1500,                         // training episode budget of every cell
//    "train_scenarios": ["maze_05"],           // replaces the curriculum stages / MAPPO scenarios
//    "eval": {"scenarios": ["maze_05", "maze_mix"], "episodes": 20},
//    "overrides": {"masac": {...}, "mappo": {...}},  // JSON merge patches, by algorithm
//    "variants": [
//      {"name": "full", "label": "Full framework", "config": "../configs/paper.json"},
//      {"name": "mappo", "config": "../configs/mappo.json", "overrides": {...}},
//      {"name": "greedy_intervention", "label": "Greedy + intervention", "scripted": "greedy+intervention"}]}
// Config paths are relative to the plan file. A cell = (variant, seed); its training config is
// the variant's config file, merge-patched by the plan's overrides for its algorithm, then the
// variant's own overrides, then seed, episodes and training scenarios; zero-shot evaluations
// of the trainers are switched off (the runner evaluates every cell itself).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace coopnav {

// The rows of the paper's tables a variant is compared with (experiment/paper_results.hpp).
// The plan names it with "paper"; by default the variant's name if that is one of these.
inline const std::vector<std::string>& PaperRowKeys() {
  static const std::vector<std::string> keys = {"full",   "mappo",  "standard_masac", "wo_intervention",
                                                "wo_demo", "wo_moe", "random",         "greedy",
                                                "greedy+intervention"};
  return keys;
}

struct PlanVariant {
  std::string name;      // directory name and key: letters, digits, '_', '-', '+'
  std::string label;     // row label in the tables (default: name)
  std::string paper;     // a PaperRowKeys() entry, or "" (no paper values)
  std::string config;    // training config path as written in the plan ("" if scripted)
  std::string config_path;  // resolved against the plan's directory
  std::string scripted;  // "random" | "greedy" | "greedy+intervention" | "greedy+intervention+safety" ("" if trained)
  std::string overrides_json = "{}";  // the variant's own merge patch
  std::string algorithm;    // "masac" | "mappo" ("" if scripted)
  std::string config_json;  // the merged training config of every cell except its seed ("" if scripted)
  bool trained() const { return scripted.empty(); }
};

struct ExperimentPlan {
  std::string source;  // the plan file (for messages)
  std::string description;
  std::vector<std::uint64_t> seeds;
  int episodes = 0;
  std::vector<std::string> train_scenarios;
  std::vector<std::string> eval_scenarios;
  int eval_episodes = 20;
  std::map<std::string, std::string> overrides_json;  // the plan's merge patch by algorithm name (none: no patch)
  std::vector<PlanVariant> variants;
};

// One unit of work: a variant trained (or, if scripted, only evaluated) with one seed.
struct PlanCell {
  int index = 0;  // position in PlanCells() (variant-major, then seed)
  int variant = 0;
  std::uint64_t seed = 0;
  std::string dir;  // relative to the output directory: cells/<variant>/seed-<n>
};

// Parses and validates a plan: unknown keys, wrong types, empty or duplicate lists, unknown
// scenarios, missing config files and bad merged configs are errors naming the file, the JSON
// pointer and the value. Every cell's training config is resolved once here, so a plan that
// loads will not fail later on its configs.
ExperimentPlan ParsePlan(const std::string& json_text, const std::string& source);
ExperimentPlan LoadPlan(const std::string& path);

std::vector<PlanCell> PlanCells(const ExperimentPlan& plan);

// The cell's resolved training config (JSON text; ParseTrainConfig / ParseMappoTrainConfig
// read it). Throws for a scripted variant.
std::string CellTrainConfigJson(const ExperimentPlan& plan, const PlanCell& cell);

// Everything that determines a cell's result (its training config, evaluation scenarios,
// episodes, seeds), as JSON text. The runner keeps it in the cell directory and refuses to
// reuse a finished cell whose spec differs (the plan changed under an output directory).
std::string CellSpecJson(const ExperimentPlan& plan, const PlanCell& cell);

// The seed of the cell's evaluation on every scenario (the rollouts derive one seed per episode).
std::uint64_t CellEvalSeed(const PlanCell& cell);

}  // namespace coopnav
