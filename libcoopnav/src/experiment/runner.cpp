#include "coopnav/experiment/runner.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <thread>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/env/scenario.hpp"
#include "coopnav/experiment/results.hpp"
#include "coopnav/train/run.hpp"
#include "train/run_directory.hpp"

extern char** environ;

namespace coopnav {
namespace {

namespace fs = std::filesystem;

std::string CellPath(const std::string& out_dir, const PlanCell& cell) { return out_dir + "/" + cell.dir; }

std::string ReadIfExists(const std::string& path) { return fs::is_regular_file(path) ? ReadFile(path) : std::string(); }

void Log(const std::function<void(const std::string&)>& log, const std::string& line) {
  if (log) log(line);
}

}  // namespace

bool CellFinished(const std::string& out_dir, const PlanCell& cell) {
  const std::string dir = CellPath(out_dir, cell);
  return fs::is_regular_file(dir + "/DONE") && fs::is_regular_file(dir + "/result.json");
}

void CheckCellSpec(const ExperimentPlan& plan, const std::string& out_dir, const PlanCell& cell) {
  const std::string path = CellPath(out_dir, cell) + "/spec.json";
  COOPNAV_THROW_UNLESS(ReadIfExists(path) == CellSpecJson(plan, cell),
                       path << ": this finished cell was run with a different plan (training config, evaluation or seed "
                               "changed); use a new --out directory or delete " << CellPath(out_dir, cell));
}

bool RunCell(const ExperimentPlan& plan, const std::string& out_dir, const PlanCell& cell, const std::atomic<bool>* stop,
             const std::function<void(const std::string&)>& log) {
  const PlanVariant& v = plan.variants.at(static_cast<std::size_t>(cell.variant));
  const std::string dir = CellPath(out_dir, cell);
  if (CellFinished(out_dir, cell)) {
    CheckCellSpec(plan, out_dir, cell);
    return true;
  }
  const std::string spec = CellSpecJson(plan, cell);
  const std::string old_spec = ReadIfExists(dir + "/spec.json");
  if (!old_spec.empty() && old_spec != spec) {
    // Half-written under another plan: nothing here can be reused (the log is kept, appended to).
    Log(log, dir + ": unfinished cell of a different spec; starting it afresh");
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.path().filename() != "log.txt") fs::remove_all(entry.path());
    }
  }
  fs::create_directories(dir);
  fs::remove(dir + "/DONE");
  WriteFileAtomic(dir + "/spec.json", spec);

  CellResult result;
  result.variant = v.name;
  result.seed = cell.seed;
  std::unique_ptr<EvalTeam> team;
  bool intervention = false;
  if (v.trained()) {
    const std::string run_dir = dir + "/run";
    TrainRunOptions options;
    // A cell with a checkpoint resumes (MASAC or MAPPO); one without restarts.
    options.resume = fs::is_regular_file(detail::RunDirectory(run_dir).latest());
    const std::string source = plan.source + ": variant '" + v.name + "' seed " + std::to_string(cell.seed);
    auto progress = [&](const TrainProgress& p) {
      const TrainEpisodeLog& l = p.log;
      if (l.episode % 10 != 0 && l.episode != p.budget) return;
      std::ostringstream line;
      line << v.name << " seed " << cell.seed << ": episode " << l.episode << "/" << p.budget << " stage " << l.stage
           << " eta " << l.recent_eta << " xi " << l.recent_xi << " (" << l.seconds << " s)";
      Log(log, line.str());
    };
    TrainRunSummary s;
    bool trained = false;
    if (options.resume) {
      std::string latest = ReadFile(detail::RunDirectory(run_dir).latest());
      while (!latest.empty() && std::isspace(static_cast<unsigned char>(latest.back()))) latest.pop_back();
      Log(log, run_dir + ": resuming from " + latest);
      try {
        s = TrainFromConfig("", source, run_dir, options, stop, progress);
        trained = true;
      } catch (const Error& e) {
        Log(log, run_dir + ": cannot resume (" + e.what() + "); restarting the cell's training");
      }
    }
    if (!trained) {
      fs::remove_all(run_dir);
      options.resume = false;
      s = TrainFromConfig(CellTrainConfigJson(plan, cell), source, run_dir, options, stop, progress);
    }
    if (s.interrupted || (stop && stop->load())) return false;
    result.kind = "trained";
    result.algorithm = s.algorithm;
    result.train = s;
    team = EvalTeam::FromRun(run_dir, v.name);
    intervention = team->default_intervention();
  } else {
    // "greedy+intervention[+safety]": the greedy policy with the override (and the safety filter).
    const bool with = v.scripted.rfind("greedy+intervention", 0) == 0;
    TaskConfig task;
    task.safety.enabled = v.scripted == "greedy+intervention+safety";
    team = EvalTeam::Scripted(with ? "greedy" : v.scripted, SimConfig{}, task);
    intervention = with;
    result.kind = "scripted";
    result.algorithm = v.scripted;
  }
  for (const std::string& scenario : plan.eval_scenarios) {
    if (stop && stop->load()) return false;
    const RolloutReport r = team->Evaluate(scenario, plan.eval_episodes, CellEvalSeed(cell), intervention, /*record_episode=*/0);
    result.evaluations.push_back({scenario, intervention, r.summary});
    const auto& ep = r.records.front();
    const std::string title = v.label + " seed " + std::to_string(cell.seed) + ": " + r.scenario + " " + ep.record.variant +
                              (ep.record.AllArrived() ? " (all arrived)" : " (not all arrived)");
    WriteFileAtomic(dir + "/" + fs::path(scenario).stem().string() + ".svg",
                    RolloutTrajectorySvg(LoadScenario(ExpandScenarioPool(scenario).front(), team->sim().uav.radius), ep, title));
    std::ostringstream line;
    line << v.name << " seed " << cell.seed << ": " << scenario << " eta " << r.summary.eta << " xi " << r.summary.xi
         << " terminal_distance " << r.summary.terminal_distance;
    Log(log, line.str());
  }
  WriteFileAtomic(dir + "/result.json", CellResultJson(result));
  WriteFileAtomic(dir + "/DONE", "done\n");  // last: the cell counts as finished only now
  return true;
}

std::vector<CellOutcome> RunCellsInProcesses(const ExperimentPlan& plan, const std::string& out_dir,
                                             const std::vector<int>& cells, const std::vector<std::string>& argv_prefix,
                                             int jobs, const std::atomic<bool>* stop,
                                             const std::function<void(const std::string&, const CellOutcome&)>& on_event) {
  COOPNAV_THROW_UNLESS(!argv_prefix.empty(), "RunCellsInProcesses: empty worker command");
  COOPNAV_THROW_UNLESS(jobs >= 1, "--jobs: expected at least 1, got " << jobs);
  const std::vector<PlanCell> all = PlanCells(plan);
  using Clock = std::chrono::steady_clock;
  struct Running {
    pid_t pid;
    CellOutcome outcome;
    Clock::time_point start;
  };
  std::vector<Running> running;
  std::vector<CellOutcome> done;
  std::size_t next = 0;
  bool forwarded = false;
  for (;;) {
    const bool stopping = stop && stop->load();
    if (running.empty() && (stopping || next >= cells.size())) break;
    while (!stopping && next < cells.size() && static_cast<int>(running.size()) < jobs) {
      const PlanCell& cell = all.at(static_cast<std::size_t>(cells[next++]));
      const std::string dir = CellPath(out_dir, cell);
      fs::create_directories(dir);
      CellOutcome o;
      o.cell = cell.index;
      o.log_path = dir + "/log.txt";
      std::vector<std::string> args = argv_prefix;
      args.push_back("--cell");
      args.push_back(std::to_string(cell.index));
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      posix_spawn_file_actions_t actions;
      posix_spawn_file_actions_init(&actions);
      posix_spawn_file_actions_addopen(&actions, 1, o.log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      posix_spawn_file_actions_adddup2(&actions, 1, 2);
      pid_t pid = 0;
      const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
      posix_spawn_file_actions_destroy(&actions);
      if (rc != 0) {
        o.exit_code = 127;
        WriteFileAtomic(o.log_path, std::string("could not start ") + argv[0] + ": " + std::strerror(rc) + "\n");
        if (on_event) on_event("end", o);
        done.push_back(o);
        continue;
      }
      running.push_back({pid, o, Clock::now()});
      if (on_event) on_event("start", o);
    }
    if (stopping && !forwarded) {
      for (const Running& r : running) kill(r.pid, SIGTERM);
      forwarded = true;
    }
    bool reaped = false;
    for (std::size_t k = 0; k < running.size();) {
      int status = 0;
      const pid_t got = waitpid(running[k].pid, &status, WNOHANG);
      if (got == running[k].pid || (got < 0 && errno == ECHILD)) {
        CellOutcome o = running[k].outcome;
        o.exit_code = got < 0 ? 1 : WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        o.seconds = std::chrono::duration<double>(Clock::now() - running[k].start).count();
        o.ok = o.exit_code == 0 && CellFinished(out_dir, all.at(static_cast<std::size_t>(o.cell)));
        if (on_event) on_event("end", o);
        done.push_back(o);
        running.erase(running.begin() + static_cast<std::ptrdiff_t>(k));
        reaped = true;
      } else {
        ++k;
      }
    }
    if (!reaped) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return done;
}

}  // namespace coopnav
