// Hand-written SVG figures of an experiment (no dependencies): learning curves of eta and xi
// over training episodes per variant (mean over seeds, min-max band), gate weights per agent and
// expert (grouped bars), who flew the agent-steps per variant (grouped bars), and a copy of one
// representative trajectory per variant.
#pragma once

#include <string>
#include <vector>

#include "coopnav/experiment/plan.hpp"
#include "coopnav/experiment/results.hpp"

namespace coopnav::detail {

// One evaluation point of a training run's events.jsonl: the trainer's periodic evaluation
// (MASAC: the current stage; MAPPO: the mean over its training scenarios at that episode).
struct CurvePoint {
  int episode = 0;
  double eta = 0.0, xi = 0.0;
};
std::vector<CurvePoint> ReadEvaluationCurve(const std::string& events_jsonl_path);

struct CurveBand {
  std::string label;
  std::vector<double> x, mean, lo, hi;
};
// Per-episode mean, min and max over the runs that have an evaluation at that episode.
CurveBand PoolCurves(const std::string& label, const std::vector<std::vector<CurvePoint>>& runs, bool eta);

std::string LineChartSvg(const std::string& title, const std::string& y_label, const std::vector<CurveBand>& bands);
// groups: one per agent (label), each with one bar per expert; values in [0, 1]. `series` names
// the bars of a group in the legend (empty: "expert 1", "expert 2", ...), `y_label` the axis.
std::string GroupedBarSvg(const std::string& title, const std::vector<std::string>& group_labels,
                          const std::vector<std::vector<double>>& values, const std::vector<std::string>& series = {},
                          const std::string& y_label = "mean gate weight");

// Writes OUT/figures/*.svg for the finished cells; returns the files written (relative to OUT).
std::vector<std::string> WriteExperimentFigures(const ExperimentPlan& plan, const std::string& out_dir,
                                                const std::vector<PlanCell>& cells, const std::vector<PooledResult>& pooled);

}  // namespace coopnav::detail
