#include "experiment/figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "coopnav/core/io.hpp"
#include "coopnav/experiment/runner.hpp"
#include "core/json.hpp"
#include "experiment/paper_results.hpp"

namespace coopnav::detail {
namespace {

namespace fs = std::filesystem;

const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
constexpr int kPaletteSize = 10;

std::string Escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string Num(double x) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  s << x;
  return s.str();
}

std::string Tick(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

}  // namespace

std::vector<CurvePoint> ReadEvaluationCurve(const std::string& path) {
  std::vector<CurvePoint> out;
  std::ifstream in(path);
  if (!in) return out;
  std::map<int, std::pair<std::vector<double>, std::vector<double>>> by_episode;
  std::string line;
  while (std::getline(in, line)) {
    if (line.find("\"evaluation\"") == std::string::npos) continue;
    const Json j = Json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (!j.is_object() || j.value("event", "") != "evaluation") continue;
    if (!j.contains("episode") || !j.contains("eta") || !j.contains("xi")) continue;
    auto& e = by_episode[j["episode"].get<int>()];
    e.first.push_back(j["eta"].get<double>());
    e.second.push_back(j["xi"].get<double>());
  }
  for (const auto& [episode, values] : by_episode) {
    CurvePoint p;
    p.episode = episode;
    for (double x : values.first) p.eta += x / values.first.size();
    for (double x : values.second) p.xi += x / values.second.size();
    out.push_back(p);
  }
  return out;
}

CurveBand PoolCurves(const std::string& label, const std::vector<std::vector<CurvePoint>>& runs, bool eta) {
  std::map<int, std::vector<double>> at;
  for (const auto& run : runs) {
    for (const CurvePoint& p : run) at[p.episode].push_back(eta ? p.eta : p.xi);
  }
  CurveBand b;
  b.label = label;
  for (const auto& [episode, v] : at) {
    double sum = 0.0;
    for (double x : v) sum += x;
    b.x.push_back(episode);
    b.mean.push_back(sum / v.size());
    b.lo.push_back(*std::min_element(v.begin(), v.end()));
    b.hi.push_back(*std::max_element(v.begin(), v.end()));
  }
  return b;
}

std::string LineChartSvg(const std::string& title, const std::string& y_label, const std::vector<CurveBand>& bands) {
  constexpr const char* kNoData = " (no data)";
  // The legend column fits its longest entry: a label starts 44 px into the column (after the
  // swatch) and takes about 6.6 px per character at 12 px sans-serif, plus a 10 px margin; at
  // least 200 px, which holds the two footer lines. Long variant labels are not cut off.
  std::size_t longest = 0;
  for (const auto& b : bands) longest = std::max(longest, b.label.size() + (b.x.empty() ? std::strlen(kNoData) : 0));
  const double right = static_cast<double>(std::max<std::size_t>(200, 54 + 33 * longest / 5));
  const double pw = 500, h = 440, left = 60, top = 40, bottom = 50;
  const double w = left + pw + right, ph = h - top - bottom;
  double x_max = 1.0;
  for (const auto& b : bands) {
    for (double x : b.x) x_max = std::max(x_max, x);
  }
  auto X = [&](double x) { return left + pw * x / x_max; };
  auto Y = [&](double y) { return top + ph * (1.0 - std::clamp(y, 0.0, 1.0)); };
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h << "\" viewBox=\"0 0 " << w << " " << h
    << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << "<text x=\"" << left << "\" y=\"22\" font-size=\"15\">" << Escape(title) << "</text>\n";
  for (int k = 0; k <= 4; ++k) {
    const double y = k / 4.0;
    o << "<line x1=\"" << left << "\" x2=\"" << left + pw << "\" y1=\"" << Num(Y(y)) << "\" y2=\"" << Num(Y(y))
      << "\" stroke=\"#ddd\"/><text x=\"" << left - 8 << "\" y=\"" << Num(Y(y) + 4) << "\" text-anchor=\"end\">" << Tick(y)
      << "</text>\n";
    const double xv = std::round(x_max * k / 4.0);
    o << "<text x=\"" << Num(X(xv)) << "\" y=\"" << top + ph + 18 << "\" text-anchor=\"middle\">" << Tick(xv) << "</text>\n";
  }
  o << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph
    << "\" fill=\"none\" stroke=\"#333\"/>\n<text x=\"" << left + pw / 2 << "\" y=\"" << h - 12
    << "\" text-anchor=\"middle\">training episode</text>\n<text transform=\"translate(16," << top + ph / 2
    << ") rotate(-90)\" text-anchor=\"middle\">" << Escape(y_label) << "</text>\n";
  for (std::size_t i = 0; i < bands.size(); ++i) {
    const CurveBand& b = bands[i];
    const char* color = kPalette[i % kPaletteSize];
    if (!b.x.empty()) {
      o << "<polygon fill=\"" << color << "\" fill-opacity=\"0.15\" stroke=\"none\" points=\"";
      for (std::size_t k = 0; k < b.x.size(); ++k) o << Num(X(b.x[k])) << "," << Num(Y(b.hi[k])) << " ";
      for (std::size_t k = b.x.size(); k-- > 0;) o << Num(X(b.x[k])) << "," << Num(Y(b.lo[k])) << " ";
      o << "\"/>\n<polyline fill=\"none\" stroke=\"" << color << "\" stroke-width=\"2\" points=\"";
      for (std::size_t k = 0; k < b.x.size(); ++k) o << Num(X(b.x[k])) << "," << Num(Y(b.mean[k])) << " ";
      o << "\"/>\n";
      for (std::size_t k = 0; k < b.x.size(); ++k) {
        o << "<circle cx=\"" << Num(X(b.x[k])) << "\" cy=\"" << Num(Y(b.mean[k])) << "\" r=\"2.5\" fill=\"" << color << "\"/>\n";
      }
    }
    const double ly = top + 14 + 20.0 * static_cast<double>(i);
    o << "<line x1=\"" << left + pw + 14 << "\" x2=\"" << left + pw + 38 << "\" y1=\"" << ly << "\" y2=\"" << ly
      << "\" stroke=\"" << color << "\" stroke-width=\"3\"/><text x=\"" << left + pw + 44 << "\" y=\"" << ly + 4 << "\">"
      << Escape(b.label) << (b.x.empty() ? kNoData : "") << "</text>\n";
  }
  o << "<text x=\"" << left + pw + 14 << "\" y=\"" << top + ph << "\" fill=\"#555\">line: mean over seeds</text>\n"
    << "<text x=\"" << left + pw + 14 << "\" y=\"" << top + ph + 16 << "\" fill=\"#555\">band: min-max over seeds</text>\n"
    << "</svg>\n";
  return o.str();
}

std::string GroupedBarSvg(const std::string& title, const std::vector<std::string>& group_labels,
                          const std::vector<std::vector<double>>& values, const std::vector<std::string>& series,
                          const std::string& y_label) {
  auto series_name = [&](std::size_t e) { return e < series.size() ? series[e] : "expert " + std::to_string(e + 1); };
  std::size_t experts = 0;
  for (const auto& g : values) experts = std::max(experts, g.size());
  const double left = 60, right = 140, top = 40, bottom = 50, bar = 22, gap = 24;
  const double group_w = bar * static_cast<double>(experts) + gap;
  const double pw = std::max(200.0, group_w * static_cast<double>(values.size()) + gap), ph = 300;
  const double w = left + pw + right, h = top + ph + bottom;
  auto Y = [&](double y) { return top + ph * (1.0 - std::clamp(y, 0.0, 1.0)); };
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << Num(w) << "\" height=\"" << Num(h) << "\" viewBox=\"0 0 "
    << Num(w) << " " << Num(h) << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << "<text x=\"" << left << "\" y=\"22\" font-size=\"15\">" << Escape(title) << "</text>\n";
  for (int k = 0; k <= 4; ++k) {
    const double y = k / 4.0;
    o << "<line x1=\"" << left << "\" x2=\"" << Num(left + pw) << "\" y1=\"" << Num(Y(y)) << "\" y2=\"" << Num(Y(y))
      << "\" stroke=\"#ddd\"/><text x=\"" << left - 8 << "\" y=\"" << Num(Y(y) + 4) << "\" text-anchor=\"end\">" << Tick(y)
      << "</text>\n";
  }
  o << "<text transform=\"translate(16," << top + ph / 2 << ") rotate(-90)\" text-anchor=\"middle\">" << Escape(y_label)
    << "</text>\n";
  for (std::size_t g = 0; g < values.size(); ++g) {
    const double x0 = left + gap + group_w * static_cast<double>(g);
    for (std::size_t e = 0; e < values[g].size(); ++e) {
      const double v = values[g][e];
      o << "<rect x=\"" << Num(x0 + bar * static_cast<double>(e)) << "\" y=\"" << Num(Y(v)) << "\" width=\"" << bar - 2
        << "\" height=\"" << Num(Y(0) - Y(v)) << "\" fill=\"" << kPalette[e % kPaletteSize] << "\"><title>"
        << Escape(g < group_labels.size() ? group_labels[g] : "") << " " << Escape(series_name(e)) << ": " << v
        << "</title></rect>\n";
    }
    o << "<text x=\"" << Num(x0 + bar * static_cast<double>(values[g].size()) / 2) << "\" y=\"" << top + ph + 18
      << "\" text-anchor=\"middle\">" << Escape(g < group_labels.size() ? group_labels[g] : "") << "</text>\n";
  }
  o << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << Num(pw) << "\" height=\"" << ph
    << "\" fill=\"none\" stroke=\"#333\"/>\n";
  for (std::size_t e = 0; e < experts; ++e) {
    const double ly = top + 14 + 20.0 * static_cast<double>(e);
    o << "<rect x=\"" << Num(left + pw + 14) << "\" y=\"" << ly - 9 << "\" width=\"14\" height=\"12\" fill=\""
      << kPalette[e % kPaletteSize] << "\"/><text x=\"" << Num(left + pw + 34) << "\" y=\"" << ly + 2 << "\">"
      << Escape(series_name(e)) << "</text>\n";
  }
  o << "</svg>\n";
  return o.str();
}

std::vector<std::string> WriteExperimentFigures(const ExperimentPlan& plan, const std::string& out_dir,
                                                const std::vector<PlanCell>& cells, const std::vector<PooledResult>& pooled) {
  std::vector<std::string> files;
  fs::create_directories(out_dir + "/figures");
  auto write = [&](const std::string& name, const std::string& svg) {
    WriteFileAtomic(out_dir + "/figures/" + name, svg);
    files.push_back("figures/" + name);
  };
  // The scenario of the representative trajectories and gate weights: maze_mix if evaluated.
  std::string scenario = plan.eval_scenarios.back();
  for (const auto& s : plan.eval_scenarios) {
    if (s == "maze_mix") scenario = s;
  }
  const std::string stem = fs::path(scenario).stem().string();
  std::vector<CurveBand> eta_bands, xi_bands;
  for (std::size_t v = 0; v < plan.variants.size(); ++v) {
    const PlanVariant& variant = plan.variants[v];
    std::vector<std::vector<CurvePoint>> runs;
    std::string first_dir;
    for (const PlanCell& c : cells) {
      if (c.variant != static_cast<int>(v) || !CellFinished(out_dir, c)) continue;
      if (first_dir.empty()) first_dir = out_dir + "/" + c.dir;
      if (variant.trained()) runs.push_back(ReadEvaluationCurve(out_dir + "/" + c.dir + "/run/events.jsonl"));
    }
    if (variant.trained()) {
      eta_bands.push_back(PoolCurves(variant.label, runs, /*eta=*/true));
      xi_bands.push_back(PoolCurves(variant.label, runs, /*eta=*/false));
    }
    if (!first_dir.empty() && fs::is_regular_file(first_dir + "/" + stem + ".svg")) {
      write("trajectory_" + variant.name + "_" + stem + ".svg", ReadFile(first_dir + "/" + stem + ".svg"));
    }
  }
  std::string stages;
  for (const auto& s : plan.train_scenarios) stages += (stages.empty() ? "" : ", ") + s;
  write("eta_vs_episode.svg", LineChartSvg("Cooperative success rate eta during training (" + stages + ")", "eta", eta_bands));
  write("xi_vs_episode.svg", LineChartSvg("Collision rate xi during training (" + stages + ")", "xi", xi_bands));
  // Who flew the agent-steps (ours, docs/task.md "Metrics"): per evaluation scenario, one group per
  // variant with its mean shares over seeds.
  for (const std::string& evaluated : plan.eval_scenarios) {
    std::vector<std::string> labels;
    std::vector<std::vector<double>> shares;
    for (const PooledResult& p : pooled) {
      if (p.scenario != evaluated || p.beyond_seeds == 0) continue;
      labels.push_back(p.label);
      shares.emplace_back();
      for (const SeedStat& share : p.flown_share) shares.back().push_back(share.mean);
    }
    if (shares.empty()) continue;
    std::vector<std::string> series;
    for (int k = 0; k < kNumFlown; ++k) series.push_back(FlownName(static_cast<Flown>(k)));
    write("who_flew_" + fs::path(evaluated).stem().string() + ".svg",
          GroupedBarSvg("Who flew the agent-steps on " + evaluated + " (mean over seeds)", labels, shares, series,
                        "share of agent-steps"));
  }
  for (const PooledResult& p : pooled) {
    if (p.scenario != scenario || p.gate_weights.empty()) continue;
    std::vector<std::string> labels;
    std::vector<std::vector<double>> values = p.gate_weights;
    for (std::size_t i = 0; i < p.gate_weights.size(); ++i) labels.push_back("UAV " + std::to_string(i + 1));
    if (p.paper == "full" && scenario == "maze_mix") {
      const auto& w = PaperGateWeights();
      for (std::size_t i = 0; i < w.size(); ++i) {
        labels.push_back("paper UAV " + std::to_string(i + 1));
        values.push_back(w[i]);
      }
    }
    write("gate_weights_" + p.variant + "_" + stem + ".svg",
          GroupedBarSvg("Mean gate weights, " + p.label + " on " + scenario + " (" + std::to_string(p.seeds) + " seeds)", labels,
                        values));
  }
  return files;
}

}  // namespace coopnav::detail
