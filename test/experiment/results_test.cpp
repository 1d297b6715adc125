// Aggregation of cell results over seeds and the tables, on synthetic cells with hand-computed
// pooled numbers.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <nlohmann/json.hpp>

#include "coopnav/experiment/plan.hpp"
#include "coopnav/experiment/results.hpp"
#include "experiment/figures.hpp"

using namespace coopnav;

namespace {
ExperimentPlan SyntheticPlan() {
  ExperimentPlan plan;
  plan.source = "synthetic.json";
  plan.seeds = {1, 2, 3};
  plan.episodes = 10;
  plan.train_scenarios = {"maze_05"};
  plan.eval_scenarios = {"maze_05", "maze_mix"};
  plan.eval_episodes = 20;
  PlanVariant full;
  full.name = "full";
  full.label = "Full framework";
  full.paper = "full";
  full.config = "x.json";
  full.algorithm = "masac";
  PlanVariant greedy;
  greedy.name = "greedy";
  greedy.label = "Greedy";
  greedy.paper = "greedy";
  greedy.scripted = "greedy";
  plan.variants = {full, greedy};
  return plan;
}

ScenarioResult Eval(const std::string& scenario, int arrived, int collided, double distance, double gap, int gap_episodes,
                    std::vector<std::vector<double>> gates = {}) {
  ScenarioResult r;
  r.scenario = scenario;
  r.intervention = true;
  r.beyond_s12 = false;  // S12's metrics only; SetBeyondS12 adds ours
  MetricSummary& s = r.summary;
  s.episodes = 20;
  s.all_arrived_episodes = arrived;
  s.collision_episodes = collided;
  s.eta = arrived / 20.0;
  s.xi = collided / 20.0;
  s.terminal_distance = distance;
  s.arrival_gap = gap;
  s.arrival_gap_episodes = gap_episodes;
  s.spl = 0.5;
  s.intervention_rate = 0.1;
  s.episode_length = 300;
  s.per_agent_success = {0.5, 0.5};
  s.mean_gate_weights = std::move(gates);
  return r;
}

std::vector<CellResult> SyntheticCells() {
  std::vector<CellResult> cells;
  const int arrived[3] = {10, 15, 5};
  const int collided[3] = {2, 0, 4};
  const double distance[3] = {2.0, 3.0, 4.0};
  const double gap[3] = {10.0, 20.0, 0.0};
  const int gap_episodes[3] = {10, 15, 0};
  const double gate[3] = {0.2, 0.4, 0.6};
  for (int s = 0; s < 3; ++s) {
    CellResult c;
    c.variant = "full";
    c.seed = static_cast<std::uint64_t>(s + 1);
    c.kind = "trained";
    c.algorithm = "masac";
    c.train.episodes = 10;
    c.evaluations.push_back(Eval("maze_05", 20, 0, 1.0, 5.0, 20, {{1.0, 0.0}, {0.0, 1.0}}));
    c.evaluations.push_back(Eval("maze_mix", arrived[s], collided[s], distance[s], gap[s], gap_episodes[s],
                                 {{gate[s], 1.0 - gate[s]}, {0.5, 0.5}}));
    cells.push_back(c);
  }
  CellResult g;
  g.variant = "greedy";
  g.seed = 1;
  g.kind = "scripted";
  g.algorithm = "greedy";
  g.evaluations.push_back(Eval("maze_05", 0, 20, 8.0, 0.0, 0));
  cells.push_back(g);
  return cells;
}
}  // namespace

TEST_CASE("The Student t interval over seeds matches hand values", "[experiment][results]") {
  const SeedStat s = StudentTOverSeeds({2.0, 3.0, 4.0});  // mean 3, sd 1, t(2) = 4.303
  CHECK(s.mean == Approx(3.0));
  CHECK(s.ci.lo == Approx(3.0 - 4.303 / std::sqrt(3.0)));
  CHECK(s.ci.hi == Approx(3.0 + 4.303 / std::sqrt(3.0)));
  const SeedStat one = StudentTOverSeeds({7.0});
  CHECK(one.mean == 7.0);
  CHECK(std::isnan(one.ci.lo));
  // Clipped to the metric's range: rates (0, 0, 0.3) have mean 0.1 and half-width 0.745.
  const SeedStat rate = StudentTOverSeeds({0.0, 0.0, 0.3}, 0.0, 1.0);
  CHECK(rate.ci.lo == 0.0);
  CHECK(rate.ci.hi == Approx(0.1 + 4.303 * std::sqrt(0.03) / std::sqrt(3.0)));
  CHECK(StudentTOverSeeds({0.9, 1.0, 1.0}, 0.0, 1.0).ci.hi == 1.0);
  CHECK(StudentT975(1) == Approx(12.706));
  CHECK(StudentT975(100) == Approx(1.96));
}

TEST_CASE("Pooling over seeds: Wilson for the pooled rates, t over seeds for the means", "[experiment][results]") {
  const ExperimentPlan plan = SyntheticPlan();
  const std::vector<PooledResult> pooled = PoolResults(plan, SyntheticCells());
  REQUIRE(pooled.size() == 3);  // full x 2 scenarios, greedy x maze_05 (no maze_mix result)
  const PooledResult& mix = pooled[1];
  CHECK(mix.variant == "full");
  CHECK(mix.scenario == "maze_mix");
  CHECK(mix.seeds == 3);
  CHECK(mix.episodes == 60);
  CHECK(mix.arrived_episodes == 30);
  CHECK(mix.eta == Approx(0.5));
  // Wilson 30/60 by hand: centre 0.5, half-width 1.96 sqrt(0.25/60 + 1.96^2/14400) / (1 + 1.96^2/60) = 0.12265.
  CHECK(mix.eta_ci.lo == Approx(0.37735).margin(1e-4));
  CHECK(mix.eta_ci.hi == Approx(0.62265).margin(1e-4));
  CHECK(mix.xi == Approx(0.1));  // 6/60
  CHECK(mix.eta_seeds.mean == Approx(0.5));
  CHECK(mix.terminal_distance.mean == Approx(3.0));
  CHECK(mix.terminal_distance.ci.lo == Approx(3.0 - 2.4843).margin(1e-3));
  CHECK(mix.terminal_distance.ci.hi == Approx(3.0 + 2.4843).margin(1e-3));
  // Arrival gap: only seeds with an all-arrived episode count (10 and 20).
  CHECK(mix.arrival_gap.per_seed.size() == 2);
  CHECK(mix.arrival_gap.mean == Approx(15.0));
  REQUIRE(mix.gate_weights.size() == 2);
  CHECK(mix.gate_weights[0][0] == Approx(0.4));
  CHECK(mix.gate_weights[0][1] == Approx(0.6));
  CHECK(mix.gate_weights[1][0] == Approx(0.5));
  const PooledResult& greedy = pooled[2];
  CHECK(greedy.variant == "greedy");
  CHECK(greedy.seeds == 1);
  CHECK(greedy.eta == 0.0);
  CHECK(greedy.xi == 1.0);
  CHECK(std::isnan(greedy.terminal_distance.ci.lo));
  CHECK(greedy.gate_weights.empty());
}

TEST_CASE("Cell results round-trip through their JSON", "[experiment][results]") {
  const CellResult c = SyntheticCells()[1];
  const CellResult back = ParseCellResult(CellResultJson(c), "result.json");
  CHECK(back.variant == c.variant);
  CHECK(back.seed == c.seed);
  REQUIRE(back.evaluations.size() == 2);
  CHECK(back.evaluations[1].summary.all_arrived_episodes == 15);
  CHECK(back.evaluations[1].summary.mean_gate_weights == c.evaluations[1].summary.mean_gate_weights);
  CHECK_THROWS_WITH(ParseCellResult("{\"variant\": 3}", "r.json"), Catch::Contains("r.json: /variant"));
}

TEST_CASE("The tables put our pooled values beside the paper's", "[experiment][results]") {
  const ExperimentPlan plan = SyntheticPlan();
  const std::vector<PooledResult> pooled = PoolResults(plan, SyntheticCells());
  const std::string md = TablesMarkdown(plan, pooled, {"cells/greedy/seed-2"});
  INFO(md);
  // Evaluation results: maze_mix row with ours (Wilson) and the paper's 0.750 / 0.100 / 3.260.
  CHECK(md.find("| maze_mix | Unseen (test) | 0.500 [0.377, 0.623] | 0.750 | 0.100 [") != std::string::npos);
  CHECK(md.find("| 3.000 [0.516, 5.484] | 3.260 | 3 × 20 |") != std::string::npos);
  // Rows the plan did not evaluate still show the paper's values.
  CHECK(md.find("| maze_04 | Local optima | — | 0.800 | — | 0.400 | — | 3.348 | — |") != std::string::npos);
  // Comparison: the scripted row, no paper values for it.
  CHECK(md.find("| maze_05 | Greedy | 0.000 [0.000, 0.161] | — | 1.000 [0.839, 1.000] | — | 8.000 | — | 1 × 20 |") !=
        std::string::npos);
  CHECK(md.find("| maze_05 | Full framework | 1.000 [0.940, 1.000] | 0.800 |") != std::string::npos);
  // Transfer table, gate weights with the paper's, and the missing cell.
  CHECK(md.find("## Cross-scenario transfer results") != std::string::npos);
  CHECK(md.find("UAV 1 [0.400, 0.600] UAV 2 [0.500, 0.500] — paper: UAV 1 [0.000, 0.026, 0.000, 0.974]") != std::string::npos);
  CHECK(md.find("`cells/greedy/seed-2`") != std::string::npos);

  const auto j = nlohmann::json::parse(ResultsJson(plan, SyntheticCells(), pooled, {}));
  CHECK(j["cells"].size() == 4);
  CHECK(j["pooled"][1]["eta"] == 0.5);
  CHECK(j["pooled"][1]["arrival_gap"]["mean"] == 15.0);
  CHECK(j["pooled"][2]["terminal_distance"]["ci"][0].is_null());
}

TEST_CASE("Learning curves pool evaluations over seeds with a min-max band", "[experiment][results]") {
  using detail::CurvePoint;
  const std::vector<std::vector<CurvePoint>> runs = {{{10, 0.2, 0.5}, {20, 0.4, 0.3}}, {{10, 0.6, 0.1}}};
  const detail::CurveBand eta = detail::PoolCurves("full", runs, /*eta=*/true);
  REQUIRE(eta.x.size() == 2);
  CHECK(eta.mean[0] == Approx(0.4));
  CHECK(eta.lo[0] == Approx(0.2));
  CHECK(eta.hi[0] == Approx(0.6));
  CHECK(eta.mean[1] == Approx(0.4));
  const std::string svg = detail::LineChartSvg("t <eta>", "eta", {eta});
  CHECK(svg.find("<svg") == 0);
  CHECK(svg.find("t &lt;eta&gt;") != std::string::npos);
  CHECK(svg.find("<polyline") != std::string::npos);
  CHECK(svg.find("width=\"760\"") != std::string::npos);  // short labels: the default 200 px legend
  // A long label widens the legend column instead of running off the picture.
  detail::CurveBand long_label = eta;
  long_label.label = std::string(60, 'x');
  const std::string wide = detail::LineChartSvg("t", "eta", {long_label});
  CHECK(wide.find("width=\"1010\"") != std::string::npos);  // 60 + 500 + 44 + 6.6 px x 60 characters + 10
  const std::string bars = detail::GroupedBarSvg("g", {"UAV 1"}, {{0.25, 0.75}});
  CHECK(bars.find("expert 2") != std::string::npos);
}

namespace {
// Ours beyond S12 on a synthetic evaluation of 20 episodes.
void SetBeyondS12(ScenarioResult* r, double sct, double makespan, std::array<double, kNumFlown> shares,
                  std::array<int, kNumOutcomes> outcomes, int deadlocks) {
  r->beyond_s12 = true;
  MetricSummary& s = r->summary;
  s.sct = sct;
  s.makespan = makespan;
  s.flown_share = shares;
  s.outcome_episodes = outcomes;
  s.deadlock_episodes = deadlocks;
}
}  // namespace

TEST_CASE("Beyond S12: cells keep SCT, makespan, shares and outcomes, and pooling skips results without them",
          "[experiment][results]") {
  const ExperimentPlan plan = SyntheticPlan();
  std::vector<CellResult> cells = SyntheticCells();
  // maze_mix of the three full seeds: seed 1 and 2 with the metrics, seed 3 from an earlier release.
  SetBeyondS12(&cells[0].evaluations[1], 0.40, 120.0, {0.6, 0.1, 0.2, 0.1}, {10, 2, 0, 0, 5, 3}, 6);
  SetBeyondS12(&cells[1].evaluations[1], 0.60, 100.0, {0.7, 0.1, 0.1, 0.1}, {15, 0, 0, 0, 0, 5}, 1);
  const CellResult back = ParseCellResult(CellResultJson(cells[0]), "result.json");
  REQUIRE(back.evaluations[1].beyond_s12);
  const MetricSummary& s = back.evaluations[1].summary;
  CHECK(s.sct == 0.40);
  CHECK(s.makespan == 120.0);
  CHECK(s.flown_share == std::array<double, kNumFlown>{0.6, 0.1, 0.2, 0.1});
  CHECK(s.outcome_episodes == std::array<int, kNumOutcomes>{10, 2, 0, 0, 5, 3});
  CHECK(s.outcome_rate[4] == 0.25);
  CHECK(s.deadlock_episodes == 6);
  // A result.json written before these metrics: no key, read as without them.
  nlohmann::json old = nlohmann::json::parse(CellResultJson(cells[2]));
  for (auto& e : old["evaluations"])
    for (const char* key : {"sct", "makespan", "flown_by", "outcome_episodes", "deadlock_episodes"}) e.erase(key);
  cells[2] = ParseCellResult(old.dump(), "old/result.json");
  CHECK_FALSE(cells[2].evaluations[1].beyond_s12);
  // Outcomes must account for every episode.
  nlohmann::json bad = nlohmann::json::parse(CellResultJson(cells[0]));
  bad["evaluations"][1]["outcome_episodes"]["timeout"] = 4;
  CHECK_THROWS_WITH(ParseCellResult(bad.dump(), "bad.json"), Catch::Contains("bad.json: /evaluations/1/outcome_episodes: 21"));

  const std::vector<PooledResult> pooled = PoolResults(plan, cells);
  const PooledResult& mix = pooled[1];
  CHECK(mix.seeds == 3);
  CHECK(mix.beyond_seeds == 2);
  CHECK(mix.beyond_episodes == 40);
  CHECK(mix.sct.mean == Approx(0.5));
  // t(1) = 12.706 x (sd 0.1414 / sqrt 2 = 0.1): 0.5 +- 1.27, clipped to [0, 1].
  CHECK(mix.sct.ci.lo == 0.0);
  CHECK(mix.sct.ci.hi == 1.0);
  CHECK(mix.makespan.mean == Approx(110.0));
  CHECK(mix.flown_share[static_cast<int>(Flown::kPolicy)].mean == Approx(0.65));
  CHECK(mix.outcome_episodes == std::array<int, kNumOutcomes>{25, 2, 0, 0, 5, 8});
  CHECK(mix.outcome_rate[0] == Approx(25.0 / 40));
  CHECK(mix.outcome_ci[0].lo == WilsonInterval(25, 40).lo);
  CHECK(mix.deadlock_rate == Approx(7.0 / 40));
  CHECK(mix.deadlock_ci.hi == WilsonInterval(7, 40).hi);

  const std::string md = TablesMarkdown(plan, pooled, {});
  INFO(md);
  CHECK(md.find("## Beyond S12 (ours)") != std::string::npos);
  CHECK(md.find("| maze_mix | Full framework | 2 | 0.500 [") != std::string::npos);
  CHECK(md.find("| 25 / 2 / 0 / 0 / 5 / 8 | 0.175 [") != std::string::npos);
  const auto j = nlohmann::json::parse(ResultsJson(plan, cells, pooled, {}));
  CHECK(j["pooled"][1]["sct"]["mean"] == Approx(0.5));
  CHECK(j["pooled"][1]["outcomes"]["deadlock"]["episodes"] == 5);
  CHECK(j["pooled"][1]["beyond_s12_seeds"] == 2);
  CHECK(j["pooled"][1]["eta"] == 0.5);  // S12's keys as before
  const std::string bars = detail::GroupedBarSvg("w", {"Full"}, {{0.6, 0.1, 0.2, 0.1}}, {"policy", "filter", "override", "at_goal"},
                                                 "share of agent-steps");
  CHECK(bars.find(">override</text>") != std::string::npos);
  CHECK(bars.find("share of agent-steps") != std::string::npos);
  CHECK(bars.find("expert") == std::string::npos);
}
