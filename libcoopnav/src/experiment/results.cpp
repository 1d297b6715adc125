#include "coopnav/experiment/results.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <sstream>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/experiment/runner.hpp"
#include "core/json.hpp"
#include "experiment/figures.hpp"
#include "experiment/paper_results.hpp"

namespace coopnav {
namespace {

namespace fs = std::filesystem;
using detail::Json;
using detail::JsonView;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Json NumberOrNull(double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); }
Json IntervalJson(const Interval& i) { return Json::array({NumberOrNull(i.lo), NumberOrNull(i.hi)}); }
Json SeedStatJson(const SeedStat& s) {
  Json per = Json::array();
  for (double x : s.per_seed) per.push_back(NumberOrNull(x));
  return {{"mean", NumberOrNull(s.mean)}, {"ci", IntervalJson(s.ci)}, {"per_seed", per}};
}

std::string Fixed(double x, int digits = 3) {
  if (!std::isfinite(x)) return "—";
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << x;
  return s.str();
}

// "0.750 [0.531, 0.888]"
std::string WithInterval(double x, const Interval& ci, int digits = 3) {
  std::string s = Fixed(x, digits);
  if (std::isfinite(x) && std::isfinite(ci.lo) && std::isfinite(ci.hi)) s += " [" + Fixed(ci.lo, digits) + ", " + Fixed(ci.hi, digits) + "]";
  return s;
}

std::vector<std::vector<double>> ReadMatrix(const JsonView& v) {
  v.ExpectArray();
  std::vector<std::vector<double>> m;
  for (std::size_t i = 0; i < v.Size(); ++i) {
    v[i].ExpectArray();
    std::vector<double> row;
    for (std::size_t k = 0; k < v[i].Size(); ++k) row.push_back(v[i][k].Number());
    m.push_back(std::move(row));
  }
  return m;
}

const PooledResult* Find(const std::vector<PooledResult>& pooled, const std::string& variant, const std::string& scenario) {
  for (const auto& p : pooled) {
    if (p.variant == variant && p.scenario == scenario) return &p;
  }
  return nullptr;
}

bool IsAblation(const std::string& paper) { return paper == "wo_intervention" || paper == "wo_demo" || paper == "wo_moe"; }

// Our pooled value with its interval, and the paper's, as four table cells "ours | paper".
void MetricCells(std::ostream& o, const PooledResult* p, const detail::PaperRow* paper) {
  if (p) {
    o << " " << WithInterval(p->eta, p->eta_ci) << " | " << (paper ? Fixed(paper->eta) : "—") << " | "
      << WithInterval(p->xi, p->xi_ci) << " | " << (paper ? Fixed(paper->xi) : "—") << " | "
      << WithInterval(p->terminal_distance.mean, p->terminal_distance.ci) << " | " << (paper ? Fixed(paper->distance_m) : "—")
      << " | " << p->seeds << " × " << (p->seeds > 0 ? p->episodes / p->seeds : 0) << " |\n";
  } else {
    o << " — | " << (paper ? Fixed(paper->eta) : "—") << " | — | " << (paper ? Fixed(paper->xi) : "—") << " | — | "
      << (paper ? Fixed(paper->distance_m) : "—") << " | — |\n";
  }
}

const char* kMetricHeader =
    " η (ours) | η (paper) | ξ (ours) | ξ (paper) | Dist. m (ours) | Dist. m (paper) | seeds × episodes |\n";
const char* kMetricRule = "---|---|---|---|---|---|---|\n";

}  // namespace

std::string CellResultJson(const CellResult& c) {
  Json evals = Json::array();
  for (const ScenarioResult& e : c.evaluations) {
    const MetricSummary& s = e.summary;
    Json x = {{"scenario", e.scenario},
              {"intervention", e.intervention},
              {"episodes", s.episodes},
              {"arrived_episodes", s.all_arrived_episodes},
              {"collision_episodes", s.collision_episodes},
              {"eta", s.eta},
              {"xi", s.xi},
              {"terminal_distance", s.terminal_distance},
              {"arrival_gap", s.arrival_gap_episodes > 0 ? Json(s.arrival_gap) : Json(nullptr)},
              {"arrival_gap_episodes", s.arrival_gap_episodes},
              {"spl", s.spl},
              {"intervention_rate", s.intervention_rate},
              {"episode_length", s.episode_length},
              {"per_agent_success", s.per_agent_success},
              {"gate_weights", s.mean_gate_weights}};
    if (e.beyond_s12) {  // ours beyond S12 (docs/task.md, "Metrics"), keys added beside S12's
      Json flown = Json::object(), outcomes = Json::object();
      for (int k = 0; k < kNumFlown; ++k) flown[FlownName(static_cast<Flown>(k))] = s.flown_share[k];
      for (int k = 0; k < kNumOutcomes; ++k) outcomes[OutcomeName(static_cast<EpisodeOutcome>(k))] = s.outcome_episodes[k];
      x["sct"] = s.sct;
      x["makespan"] = s.arrival_gap_episodes > 0 ? Json(s.makespan) : Json(nullptr);
      x["flown_by"] = flown;
      x["outcome_episodes"] = outcomes;
      x["deadlock_episodes"] = s.deadlock_episodes;
    }
    evals.push_back(x);
  }
  Json j = {{"variant", c.variant},
            {"seed", c.seed},
            {"kind", c.kind},
            {"algorithm", c.algorithm},
            {"train",
             {{"episodes", c.train.episodes},
              {"env_steps", c.train.env_steps},
              {"updates", c.train.updates},
              {"seconds", c.train.seconds},
              {"finished_curriculum", c.train.finished_curriculum}}},
            {"evaluations", evals}};
  return j.dump(2) + "\n";
}

CellResult ParseCellResult(const std::string& text, const std::string& source) {
  const Json root = detail::ParseJsonStrict(text, source);
  const JsonView v(root, source);
  v.ExpectObject();
  CellResult c;
  c.variant = v["variant"].String();
  c.seed = static_cast<std::uint64_t>(v["seed"].IntegerIn(0, INT64_MAX));
  c.kind = v["kind"].StringOneOf({"trained", "scripted"});
  c.algorithm = v["algorithm"].String();
  const JsonView t = v["train"];
  c.train.episodes = static_cast<int>(t["episodes"].IntegerIn(0, INT32_MAX));
  c.train.env_steps = static_cast<long>(t["env_steps"].IntegerIn(0, INT64_MAX));
  c.train.updates = static_cast<long>(t["updates"].IntegerIn(0, INT64_MAX));
  c.train.seconds = t["seconds"].Number();
  c.train.finished_curriculum = t["finished_curriculum"].Bool();
  const JsonView evals = v["evaluations"];
  evals.ExpectArray();
  for (std::size_t i = 0; i < evals.Size(); ++i) {
    const JsonView e = evals[i];
    ScenarioResult r;
    r.scenario = e["scenario"].String();
    r.intervention = e["intervention"].Bool();
    MetricSummary& s = r.summary;
    s.episodes = static_cast<int>(e["episodes"].IntegerIn(0, INT32_MAX));
    s.all_arrived_episodes = static_cast<int>(e["arrived_episodes"].IntegerIn(0, s.episodes));
    s.collision_episodes = static_cast<int>(e["collision_episodes"].IntegerIn(0, s.episodes));
    // The rates from the counts, as Summarize computes them (the file's "eta" and "xi" agree).
    s.eta = s.episodes > 0 ? static_cast<double>(s.all_arrived_episodes) / s.episodes : 0.0;
    s.xi = s.episodes > 0 ? static_cast<double>(s.collision_episodes) / s.episodes : 0.0;
    s.terminal_distance = e["terminal_distance"].Number();
    s.arrival_gap_episodes = static_cast<int>(e["arrival_gap_episodes"].IntegerIn(0, s.episodes));
    s.arrival_gap = s.arrival_gap_episodes > 0 ? e["arrival_gap"].Number() : 0.0;
    s.spl = e["spl"].Number();
    s.intervention_rate = e["intervention_rate"].Number();
    s.episode_length = e["episode_length"].Number();
    const JsonView pa = e["per_agent_success"];
    pa.ExpectArray();
    for (std::size_t k = 0; k < pa.Size(); ++k) s.per_agent_success.push_back(pa[k].Number());
    s.mean_gate_weights = ReadMatrix(e["gate_weights"]);
    // Ours beyond S12: absent from a result.json of an earlier release.
    r.beyond_s12 = e.Has("sct");
    if (r.beyond_s12) {
      s.sct = e["sct"].Number();
      s.makespan = s.arrival_gap_episodes > 0 ? e["makespan"].Number() : 0.0;
      const JsonView flown = e["flown_by"], outcomes = e["outcome_episodes"];
      for (int k = 0; k < kNumFlown; ++k) s.flown_share[k] = flown[FlownName(static_cast<Flown>(k))].Number();
      int total = 0;
      for (int k = 0; k < kNumOutcomes; ++k) {
        s.outcome_episodes[k] =
            static_cast<int>(outcomes[OutcomeName(static_cast<EpisodeOutcome>(k))].IntegerIn(0, s.episodes));
        total += s.outcome_episodes[k];
        s.outcome_rate[k] = s.episodes > 0 ? static_cast<double>(s.outcome_episodes[k]) / s.episodes : 0.0;
      }
      COOPNAV_THROW_UNLESS(total == s.episodes, source << ": /evaluations/" << i << "/outcome_episodes: " << total
                                                       << " outcomes for " << s.episodes << " episodes");
      s.deadlock_episodes = static_cast<int>(e["deadlock_episodes"].IntegerIn(0, s.episodes));
      s.deadlock_rate = s.episodes > 0 ? static_cast<double>(s.deadlock_episodes) / s.episodes : 0.0;
    }
    c.evaluations.push_back(std::move(r));
  }
  return c;
}

double StudentT975(int dof) {
  static const double table[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                                 2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                                 2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  COOPNAV_DEMAND(dof >= 1);
  return dof <= 30 ? table[dof - 1] : 1.960;
}

SeedStat StudentTOverSeeds(const std::vector<double>& values, double lo, double hi) {
  SeedStat s;
  s.per_seed = values;
  s.ci = {kNaN, kNaN};
  const int n = static_cast<int>(values.size());
  if (n == 0) {
    s.mean = kNaN;
    return s;
  }
  double sum = 0.0;
  for (double x : values) sum += x;
  s.mean = sum / n;
  if (n < 2) return s;
  double ss = 0.0;
  for (double x : values) ss += (x - s.mean) * (x - s.mean);
  const double half = StudentT975(n - 1) * std::sqrt(ss / (n - 1)) / std::sqrt(static_cast<double>(n));
  s.ci = {std::max(lo, s.mean - half), std::min(hi, s.mean + half)};
  return s;
}

std::vector<PooledResult> PoolResults(const ExperimentPlan& plan, const std::vector<CellResult>& cells) {
  std::vector<PooledResult> out;
  for (const PlanVariant& v : plan.variants) {
    for (const std::string& scenario : plan.eval_scenarios) {
      PooledResult p;
      int gated = 0;  // evaluations with gate weights
      p.variant = v.name;
      p.label = v.label;
      p.paper = v.paper;
      p.scenario = scenario;
      std::vector<double> eta, xi, dist, spl, gap, rate, length, sct, makespan;
      std::array<std::vector<double>, kNumFlown> flown;
      for (const CellResult& c : cells) {
        if (c.variant != v.name) continue;
        for (const ScenarioResult& r : c.evaluations) {
          if (r.scenario != scenario) continue;
          const MetricSummary& e = r.summary;
          ++p.seeds;
          p.episodes += e.episodes;
          p.arrived_episodes += e.all_arrived_episodes;
          p.collision_episodes += e.collision_episodes;
          eta.push_back(e.eta);
          xi.push_back(e.xi);
          dist.push_back(e.terminal_distance);
          spl.push_back(e.spl);
          if (e.arrival_gap_episodes > 0) gap.push_back(e.arrival_gap);
          rate.push_back(e.intervention_rate);
          length.push_back(e.episode_length);
          if (r.beyond_s12) {
            ++p.beyond_seeds;
            p.beyond_episodes += e.episodes;
            sct.push_back(e.sct);
            if (e.arrival_gap_episodes > 0) makespan.push_back(e.makespan);
            for (int k = 0; k < kNumFlown; ++k) flown[k].push_back(e.flown_share[k]);
            for (int k = 0; k < kNumOutcomes; ++k) p.outcome_episodes[k] += e.outcome_episodes[k];
            p.deadlock_episodes += e.deadlock_episodes;
          }
          const std::vector<std::vector<double>>& gates = e.mean_gate_weights;
          if (!gates.empty()) {
            ++gated;
            if (p.gate_weights.empty()) {
              p.gate_weights.assign(gates.size(), std::vector<double>(gates[0].size(), 0.0));
            }
            for (std::size_t i = 0; i < p.gate_weights.size() && i < gates.size(); ++i) {
              for (std::size_t k = 0; k < p.gate_weights[i].size() && k < gates[i].size(); ++k) {
                p.gate_weights[i][k] += gates[i][k];
              }
            }
          }
        }
      }
      if (p.seeds == 0) continue;
      for (auto& row : p.gate_weights) {
        for (double& w : row) w /= gated;
      }
      p.eta = static_cast<double>(p.arrived_episodes) / p.episodes;
      p.xi = static_cast<double>(p.collision_episodes) / p.episodes;
      p.eta_ci = WilsonInterval(p.arrived_episodes, p.episodes);
      p.xi_ci = WilsonInterval(p.collision_episodes, p.episodes);
      p.eta_seeds = StudentTOverSeeds(eta, 0.0, 1.0);
      p.xi_seeds = StudentTOverSeeds(xi, 0.0, 1.0);
      p.terminal_distance = StudentTOverSeeds(dist, 0.0);
      p.spl = StudentTOverSeeds(spl, 0.0, 1.0);
      p.arrival_gap = StudentTOverSeeds(gap, 0.0);
      p.intervention_rate = StudentTOverSeeds(rate, 0.0, 1.0);
      p.episode_length = StudentTOverSeeds(length, 0.0);
      p.sct = StudentTOverSeeds(sct, 0.0, 1.0);
      p.makespan = StudentTOverSeeds(makespan, 0.0);
      for (int k = 0; k < kNumFlown; ++k) p.flown_share[k] = StudentTOverSeeds(flown[k], 0.0, 1.0);
      for (int k = 0; k < kNumOutcomes; ++k) {
        p.outcome_rate[k] = p.beyond_episodes > 0 ? static_cast<double>(p.outcome_episodes[k]) / p.beyond_episodes : kNaN;
        p.outcome_ci[k] = WilsonInterval(p.outcome_episodes[k], p.beyond_episodes);
      }
      p.deadlock_rate = p.beyond_episodes > 0 ? static_cast<double>(p.deadlock_episodes) / p.beyond_episodes : kNaN;
      p.deadlock_ci = WilsonInterval(p.deadlock_episodes, p.beyond_episodes);
      out.push_back(std::move(p));
    }
  }
  return out;
}

std::string ResultsJson(const ExperimentPlan& plan, const std::vector<CellResult>& cells,
                        const std::vector<PooledResult>& pooled, const std::vector<std::string>& missing) {
  Json j = Json::object();
  j["plan"] = plan.source;
  j["description"] = plan.description;
  j["intervals"] = {{"eta", "Wilson 95% over the pooled episodes of all seeds"},
                    {"xi", "Wilson 95% over the pooled episodes of all seeds"},
                    {"means", "Student t 95% over the per-seed values (n - 1 dof; null for one seed), clipped to the metric's range"}};
  Json jc = Json::array();
  for (const CellResult& c : cells) jc.push_back(Json::parse(CellResultJson(c)));
  j["cells"] = jc;
  Json jp = Json::array();
  for (const PooledResult& p : pooled) {
    Json row = {{"variant", p.variant},
                {"label", p.label},
                {"paper_row", p.paper.empty() ? Json(nullptr) : Json(p.paper)},
                {"scenario", p.scenario},
                {"seeds", p.seeds},
                {"episodes", p.episodes},
                {"arrived_episodes", p.arrived_episodes},
                {"collision_episodes", p.collision_episodes},
                {"eta", p.eta},
                {"eta_ci", IntervalJson(p.eta_ci)},
                {"xi", p.xi},
                {"xi_ci", IntervalJson(p.xi_ci)},
                {"eta_over_seeds", SeedStatJson(p.eta_seeds)},
                {"xi_over_seeds", SeedStatJson(p.xi_seeds)},
                {"terminal_distance", SeedStatJson(p.terminal_distance)},
                {"spl", SeedStatJson(p.spl)},
                {"arrival_gap", SeedStatJson(p.arrival_gap)},
                {"intervention_rate", SeedStatJson(p.intervention_rate)},
                {"episode_length", SeedStatJson(p.episode_length)},
                {"gate_weights", p.gate_weights}};
    // Ours beyond S12 (docs/task.md, "Metrics"), keys added beside S12's.
    Json flown = Json::object(), outcomes = Json::object();
    for (int k = 0; k < kNumFlown; ++k) flown[FlownName(static_cast<Flown>(k))] = SeedStatJson(p.flown_share[k]);
    for (int k = 0; k < kNumOutcomes; ++k)
      outcomes[OutcomeName(static_cast<EpisodeOutcome>(k))] = {
          {"episodes", p.outcome_episodes[k]}, {"rate", NumberOrNull(p.outcome_rate[k])}, {"ci", IntervalJson(p.outcome_ci[k])}};
    row["beyond_s12_seeds"] = p.beyond_seeds;
    row["beyond_s12_episodes"] = p.beyond_episodes;
    row["sct"] = SeedStatJson(p.sct);
    row["makespan"] = SeedStatJson(p.makespan);
    row["flown_by"] = flown;
    row["outcomes"] = outcomes;
    row["deadlock"] = {{"episodes", p.deadlock_episodes}, {"rate", NumberOrNull(p.deadlock_rate)}, {"ci", IntervalJson(p.deadlock_ci)}};
    jp.push_back(row);
  }
  j["pooled"] = jp;
  j["missing_cells"] = missing;
  return j.dump(2) + "\n";
}

std::string TablesMarkdown(const ExperimentPlan& plan, const std::vector<PooledResult>& pooled,
                           const std::vector<std::string>& missing) {
  std::ostringstream o;
  o << "# Experiment results\n\n"
    << "Plan: `" << plan.source << "`" << (plan.description.empty() ? "" : " — " + plan.description) << "\n\n"
    << "Ours: pooled over seeds; η and ξ with Wilson 95% intervals over all episodes of all seeds, the "
       "terminal distance with a Student-t 95% interval over the per-seed means (none for one seed). "
       "Paper: the values printed in the paper (20 episodes, one run, no intervals).\n\n";
  if (!missing.empty()) {
    o << "**Incomplete:** " << missing.size() << " cell(s) have no result yet:";
    for (const auto& m : missing) o << " `" << m << "`";
    o << "\n\n";
  }
  const PlanVariant* full = nullptr;
  for (const auto& v : plan.variants) {
    if (v.paper == "full" && !full) full = &v;
  }
  // Table "Evaluation results" (tab:main_results): the full framework on every scenario.
  o << "## Evaluation results (paper Table \"Evaluation results\")\n\n";
  if (!full) {
    o << "No variant of this plan is the full framework (\"paper\": \"full\").\n\n";
  } else {
    o << "Variant `" << full->name << "` (" << full->label << ").\n\n| Scenario | Type |" << kMetricHeader << "|---|---|" << kMetricRule;
    std::vector<std::string> rows;
    for (const auto& r : detail::PaperEvaluation()) rows.push_back(r.scenario);
    for (const auto& s : plan.eval_scenarios) {
      if (!detail::FindPaperRow(detail::PaperEvaluation(), "full", s)) rows.push_back(s);
    }
    for (const auto& s : rows) {
      const auto* paper = detail::FindPaperRow(detail::PaperEvaluation(), "full", s);
      o << "| " << s << " | " << (paper ? paper->type : "—") << " |";
      MetricCells(o, Find(pooled, full->name, s), paper);
    }
    o << "\n";
  }
  // Table "Comparison results" (tab:comparison): baselines, the full framework, scripted rows.
  o << "## Comparison results (paper Table \"Comparison results\")\n\n| Scenario | Method |" << kMetricHeader << "|---|---|"
    << kMetricRule;
  for (const auto& s : plan.eval_scenarios) {
    for (const auto& v : plan.variants) {
      if (IsAblation(v.paper)) continue;
      o << "| " << s << " | " << v.label << " |";
      MetricCells(o, Find(pooled, v.name, s), detail::FindPaperRow(detail::PaperComparison(), v.paper, s));
    }
  }
  o << "\n";
  // Table "Cross-scenario transfer results" (tab:generalisation): maze_mix, full and ablations.
  o << "## Cross-scenario transfer results (paper Table \"Cross-scenario transfer results\", maze_mix)\n\n";
  bool has_mix = false;
  for (const auto& s : plan.eval_scenarios) has_mix = has_mix || s == "maze_mix";
  if (!has_mix) {
    o << "maze_mix is not an evaluation scenario of this plan.\n\n";
  } else {
    o << "| Variant |" << kMetricHeader << "|---|" << kMetricRule;
    for (const auto& v : plan.variants) {
      if (v.paper != "full" && !IsAblation(v.paper)) continue;
      o << "| " << v.label << " |";
      MetricCells(o, Find(pooled, v.name, "maze_mix"), detail::FindPaperRow(detail::PaperTransfer(), v.paper, "maze_mix"));
    }
    o << "\n";
  }
  // Gate weights (section "Structure-aware Generalisation").
  o << "## Mean gate weights per agent and expert\n\n"
    << "Per-step means of the gate's softmax over each evaluation, averaged over seeds. The paper names "
       "its full framework's experts dead end, wall, narrow, open (maze_mix); ours are learned and "
       "unnamed, so only the spread is comparable.\n\n";
  bool any_gate = false;
  for (const auto& p : pooled) {
    if (p.gate_weights.empty()) continue;
    any_gate = true;
    o << "- `" << p.variant << "` on " << p.scenario << ":";
    for (std::size_t i = 0; i < p.gate_weights.size(); ++i) {
      o << " UAV " << i + 1 << " [";
      for (std::size_t k = 0; k < p.gate_weights[i].size(); ++k) o << (k ? ", " : "") << Fixed(p.gate_weights[i][k]);
      o << "]";
    }
    if (p.paper == "full" && p.scenario == "maze_mix") {
      o << " — paper:";
      const auto& w = detail::PaperGateWeights();
      for (std::size_t i = 0; i < w.size(); ++i) {
        o << " UAV " << i + 1 << " [";
        for (std::size_t k = 0; k < w[i].size(); ++k) o << (k ? ", " : "") << Fixed(w[i][k]);
        o << "]";
      }
    }
    o << "\n";
  }
  if (!any_gate) o << "No variant with a gate was evaluated.\n";
  o << "\n";
  // Every metric of every variant.
  o << "## Every metric (ours)\n\n"
    << "| Scenario | Variant | seeds | η | ξ | Dist. m | SPL | arrival gap (steps) | intervention rate | episode length |\n"
    << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& s : plan.eval_scenarios) {
    for (const auto& v : plan.variants) {
      const PooledResult* p = Find(pooled, v.name, s);
      if (!p) continue;
      o << "| " << s << " | " << v.label << " | " << p->seeds << " | " << WithInterval(p->eta, p->eta_ci) << " | "
        << WithInterval(p->xi, p->xi_ci) << " | " << WithInterval(p->terminal_distance.mean, p->terminal_distance.ci) << " | "
        << WithInterval(p->spl.mean, p->spl.ci) << " | " << WithInterval(p->arrival_gap.mean, p->arrival_gap.ci, 1) << " | "
        << WithInterval(p->intervention_rate.mean, p->intervention_rate.ci) << " | "
        << WithInterval(p->episode_length.mean, p->episode_length.ci, 1) << " |\n";
    }
  }
  // Ours beyond S12: time, who flew, how the episodes ended.
  o << "\n## Beyond S12 (ours): SCT, makespan, who flew the agent-steps, outcomes\n\n"
    << "SCT (success weighted by completion time, per agent-episode as SPL), makespan (steps, all-arrived "
       "episodes) and the shares of agent-steps flown by the policy unchanged, corrected by the safety filter "
       "and taken over by the override (the rest hovered at the goal): Student-t 95% over the per-seed values. "
       "Outcomes: episodes pooled over seeds (arrived / static / agent / dynamic collision / deadlock / timeout), "
       "and the share of episodes with a deadlock flagged, Wilson 95% (docs/task.md, \"Metrics\"). Only seeds "
       "whose results have these metrics count.\n\n"
    << "| Scenario | Variant | seeds | SCT | makespan | policy | filter | override | outcomes (arrived / static / agent / "
       "dynamic / deadlock / timeout) | deadlock flagged |\n"
    << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& s : plan.eval_scenarios) {
    for (const auto& v : plan.variants) {
      const PooledResult* p = Find(pooled, v.name, s);
      if (!p || p->beyond_seeds == 0) continue;
      o << "| " << s << " | " << v.label << " | " << p->beyond_seeds << " | " << WithInterval(p->sct.mean, p->sct.ci) << " | "
        << WithInterval(p->makespan.mean, p->makespan.ci, 1);
      for (const Flown k : {Flown::kPolicy, Flown::kFilter, Flown::kOverride}) {
        const SeedStat& share = p->flown_share[static_cast<std::size_t>(k)];
        o << " | " << WithInterval(share.mean, share.ci);
      }
      o << " | ";
      for (int k = 0; k < kNumOutcomes; ++k) o << (k ? " / " : "") << p->outcome_episodes[k];
      o << " | " << WithInterval(p->deadlock_rate, p->deadlock_ci) << " |\n";
    }
  }
  return o.str();
}

ReportSummary WriteExperimentReport(const ExperimentPlan& plan, const std::string& out_dir) {
  ReportSummary summary;
  std::vector<CellResult> cells;
  const std::vector<PlanCell> plan_cells = PlanCells(plan);
  for (const PlanCell& cell : plan_cells) {
    if (!CellFinished(out_dir, cell)) {
      summary.missing.push_back(cell.dir);
      continue;
    }
    CheckCellSpec(plan, out_dir, cell);
    const std::string path = out_dir + "/" + cell.dir + "/result.json";
    cells.push_back(ParseCellResult(ReadFile(path), path));
  }
  summary.cells_found = static_cast<int>(cells.size());
  const std::vector<PooledResult> pooled = PoolResults(plan, cells);
  WriteFileAtomic(out_dir + "/results.json", ResultsJson(plan, cells, pooled, summary.missing));
  WriteFileAtomic(out_dir + "/tables.md", TablesMarkdown(plan, pooled, summary.missing));
  summary.files = {"results.json", "tables.md"};
  for (const std::string& f : detail::WriteExperimentFigures(plan, out_dir, plan_cells, pooled)) summary.files.push_back(f);
  return summary;
}

}  // namespace coopnav
