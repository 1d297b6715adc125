// coopnav-experiment --plan FILE --out DIR [--jobs N] [--variants A,B] [--aggregate-only]
// Runs an experiment plan (data/experiments/*.json): trains and evaluates every (variant, seed)
// cell into DIR/cells/<variant>/seed-<n>/ with up to N worker processes (default: one per
// core), skips finished cells (an interrupted plan resumes), then writes DIR/results.json,
// DIR/tables.md and DIR/figures/ from every finished cell. --variants runs only the cells of
// those variants (the rest of the plan can follow in the same DIR later). Built with
// COOPNAV_MPI and started under mpirun, rank r runs the cells i with i % ranks == r in its own
// process and rank 0 aggregates.
// Hidden: --cell I runs cell I in this process (what each worker process is).
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <thread>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/experiment/plan.hpp"
#include "coopnav/experiment/results.hpp"
#include "coopnav/experiment/runner.hpp"

#ifdef COOPNAV_MPI
#include <mpi.h>
#endif

namespace {
std::atomic<bool> g_stop{false};
extern "C" void OnSignal(int) { g_stop.store(true); }

constexpr int kExitInterrupted = 2;

std::string SelfExecutable(const char* argv0) {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(argv0) : p.string();
}

void PrintReport(const coopnav::ReportSummary& r, const std::string& out) {
  std::cout << "aggregated " << r.cells_found << " cell(s) into " << out << "/results.json, " << out << "/tables.md, "
            << out << "/figures/ (" << r.files.size() - 2 << " figures)";
  if (!r.missing.empty()) std::cout << "; " << r.missing.size() << " cell(s) missing";
  std::cout << "\n";
}

// One rank (or the only process) runs `cells` in this process, one after the other.
int RunCellsInProcess(const coopnav::ExperimentPlan& plan, const std::string& out, const std::vector<coopnav::PlanCell>& cells,
                      const std::string& prefix) {
  int failed = 0;
  for (const auto& c : cells) {
    if (g_stop.load()) break;
    const std::string log_path = out + "/" + c.dir + "/log.txt";
    try {
      std::filesystem::create_directories(out + "/" + c.dir);
      std::cout << prefix << "cell " << c.dir << ": start\n" << std::flush;
      const bool done = coopnav::RunCell(plan, out, c, &g_stop, [&](const std::string& line) {
        std::ofstream(log_path, std::ios::app) << line << "\n";
      });
      std::cout << prefix << "cell " << c.dir << (done ? ": done\n" : ": interrupted\n") << std::flush;
    } catch (const std::exception& e) {
      ++failed;
      std::ofstream(log_path, std::ios::app) << "error: " << e.what() << "\n";
      std::cerr << prefix << "cell " << c.dir << " failed: " << e.what() << " (log " << log_path << ")\n";
    }
  }
  return failed;
}

}  // namespace

int main(int argc, char** argv) {
  int rank = 0, ranks = 1;
  bool mpi = false;  // started by mpirun: ranks share the cells, no worker processes
#ifdef COOPNAV_MPI
  // Worker processes (--cell) and runs outside mpirun never touch MPI.
  bool worker = false;
  for (int i = 1; i < argc; ++i) worker = worker || std::string(argv[i]) == "--cell";
  mpi = !worker && (std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK"));
  if (mpi) {
    MPI_Init(&argc, &argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  }
#endif
  auto finish = [&](int code) {
#ifdef COOPNAV_MPI
    if (mpi) MPI_Finalize();
#endif
    return code;
  };
  CLI::App app{"coopnav-experiment: train and evaluate every cell of an experiment plan, then aggregate"};
  std::string plan_path, out;
  int jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  int cell = -1;
  bool aggregate_only = false;
  std::vector<std::string> only_variants;
  app.add_option("--plan", plan_path, "experiment plan JSON (e.g. data/experiments/smoke.json)")->required();
  app.add_option("--out", out, "output directory")->required();
  app.add_option("--jobs", jobs, "worker processes (default: one per core)")->check(CLI::Range(1, 1024));
  app.add_option("--variants", only_variants, "run only the cells of these variants (names from the plan, comma-separated)")
      ->delimiter(',');
  app.add_flag("--aggregate-only", aggregate_only, "only (re)write results.json, tables.md and figures/ from finished cells");
  app.add_option("--cell", cell, "run this one cell in this process (used by the workers)")->group("");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return finish(app.exit(e));
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  try {
    const coopnav::ExperimentPlan plan = coopnav::LoadPlan(plan_path);
    const std::vector<coopnav::PlanCell> cells = coopnav::PlanCells(plan);
    std::vector<char> selected(plan.variants.size(), only_variants.empty() ? 1 : 0);
    std::string known;  // the plan's variant names, for the error message
    for (std::size_t v = 0; v < plan.variants.size(); ++v) known += (v ? ", " : "") + plan.variants[v].name;
    for (const std::string& name : only_variants) {
      bool found = false;
      for (std::size_t v = 0; v < plan.variants.size(); ++v)
        if (plan.variants[v].name == name) selected[v] = 1, found = true;
      COOPNAV_THROW_UNLESS(found, "--variants: " << plan_path << " has no variant \"" << name << "\" (it has " << known << ")");
    }
    if (cell >= 0) {
      COOPNAV_THROW_UNLESS(cell < static_cast<int>(cells.size()),
                           "--cell: " << cell << " is out of range (the plan has " << cells.size() << " cells)");
      const bool done = coopnav::RunCell(plan, out, cells[static_cast<std::size_t>(cell)], &g_stop,
                                         [](const std::string& line) { std::cout << line << "\n" << std::flush; });
      return finish(done ? 0 : kExitInterrupted);
    }
    std::filesystem::create_directories(out);
    if (rank == 0) coopnav::WriteFileAtomic(out + "/plan.json", coopnav::ReadFile(plan_path));
    int failed = 0;
    if (!aggregate_only) {
      std::vector<coopnav::PlanCell> todo;
      for (const auto& c : cells) {
        if (!selected[static_cast<std::size_t>(c.variant)]) continue;
        if (coopnav::CellFinished(out, c)) {
          coopnav::CheckCellSpec(plan, out, c);
        } else {
          todo.push_back(c);
        }
      }
      if (rank == 0) {
        std::size_t chosen = 0;
        for (const auto& c : cells) chosen += selected[static_cast<std::size_t>(c.variant)];
        std::cout << chosen << " cells" << (chosen < cells.size() ? " of the chosen variants" : "") << ", "
                  << chosen - todo.size() << " already finished, " << todo.size() << " to run";
        if (mpi) std::cout << " on " << ranks << " MPI rank(s)";
        else std::cout << " with " << jobs << " worker process(es)";
        std::cout << "\n" << std::flush;
      }
      if (mpi) {
        std::vector<coopnav::PlanCell> mine;
        for (const auto& c : todo) {
          if (c.index % ranks == rank) mine.push_back(c);
        }
        failed = RunCellsInProcess(plan, out, mine, "rank " + std::to_string(rank) + ": ");
#ifdef COOPNAV_MPI
        int total = 0;
        MPI_Reduce(&failed, &total, 1, MPI_INT, MPI_SUM, 0, MPI_COMM_WORLD);  // also the barrier
        failed = total;
#endif
        if (rank != 0) return finish(failed > 0 || g_stop.load() ? 1 : 0);
      } else {
        std::vector<int> indices;
        for (const auto& c : todo) indices.push_back(c.index);
        const std::vector<std::string> prefix = {SelfExecutable(argv[0]), "--plan", plan_path, "--out", out};
        const auto outcomes = coopnav::RunCellsInProcesses(
            plan, out, indices, prefix, jobs, &g_stop, [&](const std::string& what, const coopnav::CellOutcome& o) {
              const std::string& dir = cells[static_cast<std::size_t>(o.cell)].dir;
              if (what == "start") {
                std::cout << "cell " << dir << ": start\n" << std::flush;
              } else if (o.ok) {
                std::cout << "cell " << dir << ": done in " << std::fixed << std::setprecision(1) << o.seconds << " s\n"
                          << std::flush;
              } else if (o.exit_code == kExitInterrupted) {
                std::cout << "cell " << dir << ": interrupted (resumes on the next run)\n" << std::flush;
              } else {
                std::cerr << "cell " << dir << ": FAILED (exit " << o.exit_code << "), log " << o.log_path << "\n";
              }
            });
        for (const auto& o : outcomes) failed += !o.ok && o.exit_code != kExitInterrupted;
      }
    }
    if (g_stop.load()) {
      std::cout << "interrupted: finished cells are kept; run the same command again to resume\n";
      return finish(kExitInterrupted);
    }
    PrintReport(coopnav::WriteExperimentReport(plan, out), out);
    if (failed > 0) {
      std::cerr << "coopnav-experiment: " << failed << " cell(s) failed (see their log.txt)\n";
      return finish(1);
    }
  } catch (const std::exception& e) {
    std::cerr << "coopnav-experiment: " << e.what() << "\n";
    return finish(1);
  }
  return finish(0);
}
