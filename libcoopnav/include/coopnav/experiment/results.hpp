// Results of an experiment: one CellResult per finished (variant, seed) cell, pooled over seeds
// per variant and evaluation scenario, and written as OUT/results.json, OUT/tables.md (the
// layouts of the paper's tables "Evaluation results", "Comparison results" and "Cross-scenario
// transfer results", ours beside the paper's) and OUT/figures/*.svg.
//
// Intervals: pooled rates (eta, xi) get the Wilson 95% interval over all episodes of all seeds;
// every mean (terminal distance, SPL, arrival gap, intervention rate, episode length, and the
// per-seed eta and xi) gets a Student-t 95% interval over the per-seed values (n - 1 degrees of
// freedom; none for a single seed).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "coopnav/experiment/plan.hpp"
#include "coopnav/task/metrics.hpp"
#include "coopnav/train/progress.hpp"

namespace coopnav {

// One evaluation of one cell on one scenario: the scenario's summary (task/metrics.hpp), as the
// evaluation computed it. A cell's result.json keeps the summary's counts and means (episodes,
// all_arrived_episodes as "arrived_episodes", collision_episodes, eta, xi, terminal_distance,
// arrival_gap and its episodes, spl, intervention_rate, episode_length, per_agent_success,
// mean_gate_weights as "gate_weights"; ours beyond S12: sct, makespan, flown_by (the four shares),
// outcome_episodes (counts by outcome) and deadlock_episodes); ParseCellResult reads those back,
// the rest stays default.
struct ScenarioResult {
  std::string scenario;
  bool intervention = false;
  MetricSummary summary;
  // The summary holds the metrics beyond S12 (docs/task.md, "Metrics"); false for a result.json
  // written before they existed, whose cells the pooled rows of those metrics leave out.
  bool beyond_s12 = true;
};

struct CellResult {
  std::string variant;
  std::uint64_t seed = 0;
  std::string kind;       // "trained" | "scripted"
  std::string algorithm;  // "masac" | "mappo" | the scripted policy
  // A trained cell's run as it ended; result.json keeps its episodes, env_steps, updates, seconds
  // and finished_curriculum (ParseCellResult reads those back). Zeros for a scripted cell.
  TrainRunSummary train;
  std::vector<ScenarioResult> evaluations;  // in the plan's evaluation order
};

std::string CellResultJson(const CellResult& result);
CellResult ParseCellResult(const std::string& json_text, const std::string& source);

// A mean over seeds with its t interval (lo = hi = NaN when it is undefined: fewer than 2 values).
struct SeedStat {
  double mean = 0.0;
  Interval ci;
  std::vector<double> per_seed;  // the values pooled (seeds without a value are left out)
};
// The interval is clipped to the metric's range [lo, hi] (a rate cannot be below 0).
SeedStat StudentTOverSeeds(const std::vector<double>& values, double lo = -std::numeric_limits<double>::infinity(),
                           double hi = std::numeric_limits<double>::infinity());
// Two-sided 95% Student-t quantile for `dof` degrees of freedom (table up to 30, then 1.96).
double StudentT975(int dof);

struct PooledResult {
  std::string variant, label, paper, scenario;
  int seeds = 0;
  int episodes = 0;  // over all seeds
  int arrived_episodes = 0, collision_episodes = 0;
  double eta = 0.0, xi = 0.0;  // pooled over every episode
  Interval eta_ci, xi_ci;      // Wilson 95%
  SeedStat eta_seeds, xi_seeds, terminal_distance, spl, arrival_gap, intervention_rate, episode_length;
  std::vector<std::vector<double>> gate_weights;  // (N, experts), mean over seeds; empty without a gate
  // Ours beyond S12, over the seeds whose results have them (beyond_seeds of the seeds,
  // beyond_episodes episodes): SCT, makespan and the shares of who flew (Flown order) as t over
  // seeds; the outcome split and the deadlock share pooled over those episodes, Wilson 95%.
  int beyond_seeds = 0, beyond_episodes = 0;
  SeedStat sct, makespan;
  std::array<SeedStat, kNumFlown> flown_share;
  std::array<int, kNumOutcomes> outcome_episodes{};
  std::array<double, kNumOutcomes> outcome_rate{};
  std::array<Interval, kNumOutcomes> outcome_ci{};
  int deadlock_episodes = 0;
  double deadlock_rate = 0.0;
  Interval deadlock_ci;
};

// Pools the cells of each (variant, scenario) over seeds, in plan order.
std::vector<PooledResult> PoolResults(const ExperimentPlan& plan, const std::vector<CellResult>& cells);

// results.json: plan, interval methods, every cell, every pooled row, the cells still missing.
std::string ResultsJson(const ExperimentPlan& plan, const std::vector<CellResult>& cells,
                        const std::vector<PooledResult>& pooled, const std::vector<std::string>& missing);

// tables.md: the paper's three tables with our values beside the paper's, the gate weights, and
// every metric of every variant.
std::string TablesMarkdown(const ExperimentPlan& plan, const std::vector<PooledResult>& pooled,
                           const std::vector<std::string>& missing);

struct ReportSummary {
  int cells_found = 0;
  std::vector<std::string> missing;  // cell directories without a result
  std::vector<std::string> files;    // written, relative to the output directory
};

// Reads every finished cell of `out_dir` and writes results.json, tables.md and figures/.
ReportSummary WriteExperimentReport(const ExperimentPlan& plan, const std::string& out_dir);

}  // namespace coopnav
