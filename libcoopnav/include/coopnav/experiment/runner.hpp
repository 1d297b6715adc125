// Running an experiment plan: every (variant, seed) cell trains into
// OUT/cells/<variant>/seed-<n>/run/ (the trainer's usual run directory), is evaluated on every
// evaluation scenario, and writes, in this order, result.json (atomically) and DONE. A cell with
// DONE is finished and skipped, so an interrupted plan resumes where it stopped; an interrupted
// MASAC cell resumes its run directory from the newest checkpoint, any other unfinished cell
// restarts cleanly.
//
// Cell directory:
//   spec.json         everything that determines the result (CellSpecJson); a finished cell
//                     whose spec differs from the plan's is refused (the plan changed)
//   run/              training run (config.json, episodes.csv, events.jsonl, checkpoints, policy)
//   result.json       the evaluations (CellResultJson), written atomically
//   <scenario>.svg    trajectories of the first evaluation episode on each scenario
//   log.txt           the worker's stdout and stderr (local multi-process mode)
//   DONE              written last
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "coopnav/experiment/plan.hpp"

namespace coopnav {

// True if the cell has its DONE marker and result.json.
bool CellFinished(const std::string& out_dir, const PlanCell& cell);

// Throws if a finished cell's spec.json differs from the plan's (stale output directory).
void CheckCellSpec(const ExperimentPlan& plan, const std::string& out_dir, const PlanCell& cell);

// Runs one cell in this process (training, evaluation, result.json, DONE); does nothing if it is
// finished. Returns false if *stop was set before the cell finished (nothing marked done).
// Throws coopnav::Error on failure. `log` receives progress lines (may be empty).
bool RunCell(const ExperimentPlan& plan, const std::string& out_dir, const PlanCell& cell,
             const std::atomic<bool>* stop = nullptr, const std::function<void(const std::string&)>& log = {});

// How one cell ended in RunCellsInProcesses.
struct CellOutcome {
  int cell = 0;
  bool ok = false;
  bool skipped = false;  // already finished before this run
  int exit_code = 0;     // of the worker (or 128 + signal)
  std::string log_path;
  double seconds = 0.0;
};

// Runs the given cells with up to `jobs` worker processes at a time: each worker is
// `argv_prefix + {"--cell", <index>}` started with posix_spawn (stdout and stderr into the cell's
// log.txt). A failing worker is reported and does not stop the others. When *stop becomes true
// (the caller's SIGINT/SIGTERM handler), SIGTERM is forwarded to every running worker, no new
// worker starts, and the call returns once all have exited. `on_event` sees "start"/"end" of
// each cell (the outcome is complete at "end").
std::vector<CellOutcome> RunCellsInProcesses(const ExperimentPlan& plan, const std::string& out_dir,
                                             const std::vector<int>& cells, const std::vector<std::string>& argv_prefix,
                                             int jobs, const std::atomic<bool>* stop,
                                             const std::function<void(const std::string& what, const CellOutcome&)>& on_event = {});

}  // namespace coopnav
