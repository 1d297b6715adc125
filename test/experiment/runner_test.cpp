// Running cells in this process: results, done markers, skipping finished cells, resuming a
// half-written one from its training checkpoint, and refusing a changed plan.
#include <catch2/catch.hpp>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <thread>
#include <fstream>
#include <nlohmann/json.hpp>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/experiment/plan.hpp"
#include "coopnav/experiment/results.hpp"
#include "coopnav/experiment/runner.hpp"

using namespace coopnav;
namespace fs = std::filesystem;

namespace {
const std::string kData = std::string(COOPNAV_SOURCE_DIR) + "/data";

// smoke.json cut down to the full framework and greedy (or MAPPO), one seed, maze_01 only.
std::string TinyPlan(const std::string& dir, bool mappo = false) {
  nlohmann::json j = nlohmann::json::parse(ReadFile(kData + "/experiments/smoke.json"));
  j["seeds"] = {5};
  j["episodes"] = 3;
  j["eval"]["scenarios"] = {"maze_01"};
  j["variants"] = {{{"name", "full"}, {"config", kData + "/configs/paper.json"}}, {{"name", "greedy"}, {"scripted", "greedy"}}};
  if (mappo) j["variants"] = {{{"name", "mappo"}, {"config", kData + "/configs/mappo.json"}}};
  fs::create_directories(dir);
  const std::string path = dir + "/plan.json";
  std::ofstream(path) << j.dump(2);
  return path;
}
}  // namespace

TEST_CASE("Finished cells are skipped and a half-written cell resumes its training", "[experiment][runner]") {
  const std::string root = std::string(COOPNAV_BINARY_DIR) + "/test_runs/experiment_runner";
  fs::remove_all(root);
  const ExperimentPlan plan = LoadPlan(TinyPlan(root));
  const std::string out = root + "/out";
  const auto cells = PlanCells(plan);
  REQUIRE(cells.size() == 2);
  for (const auto& c : cells) {
    CHECK_FALSE(CellFinished(out, c));
    CHECK(RunCell(plan, out, c));
    CHECK(CellFinished(out, c));
  }
  const std::string full = out + "/" + cells[0].dir, greedy = out + "/" + cells[1].dir;
  for (const char* f : {"spec.json", "result.json", "DONE", "maze_01.svg", "run/config.json", "run/events.jsonl", "run/LATEST"}) {
    INFO(f);
    CHECK(fs::exists(full + "/" + f));
  }
  const CellResult r = ParseCellResult(ReadFile(full + "/result.json"), "result.json");
  CHECK(r.kind == "trained");
  CHECK(r.algorithm == "masac");
  CHECK(r.train.episodes == 3);
  REQUIRE(r.evaluations.size() == 1);
  CHECK(r.evaluations[0].summary.episodes == 2);
  CHECK(r.evaluations[0].intervention);  // paper.json evaluates with the intervention
  CHECK(r.evaluations[0].summary.mean_gate_weights.size() == 2);
  const CellResult g = ParseCellResult(ReadFile(greedy + "/result.json"), "result.json");
  CHECK(g.kind == "scripted");
  CHECK_FALSE(g.evaluations[0].intervention);

  // Interrupt the full cell after training: no DONE, a torn result.
  fs::remove(full + "/DONE");
  std::ofstream(full + "/result.json") << "{\"variant\": ";
  const auto greedy_time = fs::last_write_time(greedy + "/result.json");
  std::vector<std::string> lines;
  for (const auto& c : cells) CHECK(RunCell(plan, out, c, nullptr, [&](const std::string& l) { lines.push_back(l); }));
  CHECK(fs::last_write_time(greedy + "/result.json") == greedy_time);  // skipped
  CHECK(CellFinished(out, cells[0]));
  bool resumed = false;
  for (const auto& l : lines) resumed = resumed || l.find("resuming from checkpoint-") != std::string::npos;
  CHECK(resumed);
  CHECK(ParseCellResult(ReadFile(full + "/result.json"), "result.json").train.episodes == 3);

  // The whole report from the finished cells.
  const ReportSummary s = WriteExperimentReport(plan, out);
  CHECK(s.cells_found == 2);
  CHECK(s.missing.empty());
  CHECK(fs::exists(out + "/tables.md"));
  CHECK(fs::exists(out + "/figures/eta_vs_episode.svg"));
  CHECK(fs::exists(out + "/figures/trajectory_full_maze_01.svg"));
  CHECK(fs::exists(out + "/figures/gate_weights_full_maze_01.svg"));

  // The same directory under a changed plan is refused, naming the cell.
  ExperimentPlan changed = plan;
  changed.eval_episodes = 3;
  CHECK_THROWS_WITH(CheckCellSpec(changed, out, cells[1]), Catch::Contains("different plan"));
  CHECK_THROWS_WITH(WriteExperimentReport(changed, out), Catch::Contains(cells[0].dir));
}

TEST_CASE("A half-written MAPPO cell resumes its training from the checkpoint", "[experiment][runner][mappo]") {
  const std::string root = std::string(COOPNAV_BINARY_DIR) + "/test_runs/experiment_runner_mappo";
  fs::remove_all(root);
  const ExperimentPlan plan = LoadPlan(TinyPlan(root, /*mappo=*/true));
  const std::string out = root + "/out";
  const auto cells = PlanCells(plan);
  REQUIRE(cells.size() == 1);
  CHECK(RunCell(plan, out, cells[0]));
  const std::string dir = out + "/" + cells[0].dir;
  const std::string policy = ReadFile(dir + "/run/policy.safetensors");
  CHECK(fs::exists(dir + "/run/LATEST"));
  fs::remove(dir + "/DONE");
  std::vector<std::string> lines;
  CHECK(RunCell(plan, out, cells[0], nullptr, [&](const std::string& l) { lines.push_back(l); }));
  bool resumed = false;
  for (const auto& l : lines) resumed = resumed || l.find("resuming from checkpoint-") != std::string::npos;
  CHECK(resumed);
  const CellResult r = ParseCellResult(ReadFile(dir + "/result.json"), "result.json");
  CHECK(r.algorithm == "mappo");
  CHECK(r.train.episodes == 3);
  CHECK(ReadFile(dir + "/run/policy.safetensors") == policy);  // nothing left to train
}

TEST_CASE("A stop request before a cell finishes leaves it unfinished", "[experiment][runner]") {
  const std::string root = std::string(COOPNAV_BINARY_DIR) + "/test_runs/experiment_runner_stop";
  fs::remove_all(root);
  const ExperimentPlan plan = LoadPlan(TinyPlan(root));
  const auto cells = PlanCells(plan);
  std::atomic<bool> stop{true};
  CHECK_FALSE(RunCell(plan, root + "/out", cells[1], &stop));
  CHECK_FALSE(CellFinished(root + "/out", cells[1]));
  CHECK(RunCell(plan, root + "/out", cells[1]));
  CHECK(CellFinished(root + "/out", cells[1]));
}

TEST_CASE("A failing worker is reported with its log and does not stop the others", "[experiment][runner]") {
  const std::string root = std::string(COOPNAV_BINARY_DIR) + "/test_runs/experiment_workers";
  fs::remove_all(root);
  const ExperimentPlan plan = LoadPlan(TinyPlan(root));  // cells: full seed 5 (0), greedy seed 5 (1)
  const std::string out = root + "/out";
  // Stand-in workers: cell 0 fails loudly, cell 1 "finishes" (writes its result and DONE).
  const std::string script =
      "if [ \"$2\" = 0 ]; then echo boom >&2; exit 3; fi; d=\"$0/cells/greedy/seed-5\"; "
      "echo '{}' > \"$d/result.json\"; echo done > \"$d/DONE\"";
  std::vector<std::string> events;
  const auto outcomes = RunCellsInProcesses(plan, out, {0, 1}, {"/bin/sh", "-c", script, out}, 2, nullptr,
                                            [&](const std::string& what, const CellOutcome& o) {
                                              events.push_back(what + " " + std::to_string(o.cell));
                                            });
  REQUIRE(outcomes.size() == 2);
  CHECK(events.size() == 4);
  for (const auto& o : outcomes) {
    if (o.cell == 0) {
      CHECK_FALSE(o.ok);
      CHECK(o.exit_code == 3);
      CHECK(o.log_path == out + "/cells/full/seed-5/log.txt");
      CHECK(ReadFile(o.log_path) == "boom\n");
    } else {
      CHECK(o.ok);
      CHECK(o.exit_code == 0);
    }
  }
}

TEST_CASE("A stop request is forwarded to the workers as SIGTERM", "[experiment][runner]") {
  const std::string root = std::string(COOPNAV_BINARY_DIR) + "/test_runs/experiment_workers_stop";
  fs::remove_all(root);
  const ExperimentPlan plan = LoadPlan(TinyPlan(root));
  std::atomic<bool> stop{false};
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    stop.store(true);
  });
  const auto t0 = std::chrono::steady_clock::now();
  // Both workers would sleep for a minute; the second never starts with --jobs 1.
  const auto outcomes = RunCellsInProcesses(plan, root + "/out", {0, 1}, {"/bin/sh", "-c", "exec sleep 60"}, 1, &stop);
  stopper.join();
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20));
  REQUIRE(outcomes.size() == 1);
  CHECK(outcomes[0].exit_code == 128 + SIGTERM);
  CHECK_FALSE(outcomes[0].ok);
}
