// The paper's published numbers, in one place, for the "paper" columns of tables.md.
// Su & Aouf, "Cooperative Multi-UAV Navigation in Complex Environments via Systematic
// Multi-Agent Deep Reinforcement Learning" (shared/paper/000_ed62ebca091869bf.txt):
//   kPaperEvaluation  Table "Evaluation results of the proposed framework across all scenarios
//                     (20 episodes each)" (tab:main_results), the full framework;
//   kPaperComparison  Table "Comparison results on maze_05 and the unseen test scenario
//                     maze_mix (20 episodes each)" (tab:comparison); "MASAC" there is the
//                     Standard MASAC baseline;
//   kPaperTransfer    Table "Cross-scenario transfer results on the unseen test scenario
//                     maze_mix (20 episodes)" (tab:generalisation);
//   kPaperGateWeights section "Structure-aware Generalisation": mean gate weights of the full
//                     framework on maze_mix per UAV over the experts (dead end, wall, narrow, open).
// The paper reports no intervals, SPL, arrival gaps or scripted baselines.
#pragma once

#include <string>
#include <vector>

namespace coopnav::detail {

struct PaperRow {
  const char* row;       // PaperRowKeys() entry of the variant
  const char* scenario;
  const char* type;      // the "Type" column of tab:main_results ("" elsewhere)
  double eta, xi, distance_m;
};

inline const std::vector<PaperRow>& PaperEvaluation() {
  static const std::vector<PaperRow> rows = {
      {"full", "maze_01", "Basic static", 0.950, 0.050, 1.783},  {"full", "maze_02", "Basic static", 1.000, 0.000, 1.539},
      {"full", "maze_03", "Basic static", 0.900, 0.150, 2.083},  {"full", "maze_04", "Local optima", 0.800, 0.400, 3.348},
      {"full", "maze_05", "Local optima", 0.800, 0.050, 2.510},  {"full", "maze_06", "Local optima", 1.000, 0.000, 1.527},
      {"full", "maze_07", "Dynamic obs.", 0.800, 0.200, 3.474},  {"full", "maze_mix", "Unseen (test)", 0.750, 0.100, 3.260},
  };
  return rows;
}

inline const std::vector<PaperRow>& PaperComparison() {
  static const std::vector<PaperRow> rows = {
      {"mappo", "maze_05", "", 0.550, 0.200, 2.910},  {"standard_masac", "maze_05", "", 0.500, 0.400, 7.199},
      {"full", "maze_05", "", 0.800, 0.050, 2.510},   {"mappo", "maze_mix", "", 0.300, 0.350, 11.341},
      {"standard_masac", "maze_mix", "", 0.450, 0.400, 8.151}, {"full", "maze_mix", "", 0.750, 0.100, 3.260},
  };
  return rows;
}

inline const std::vector<PaperRow>& PaperTransfer() {
  static const std::vector<PaperRow> rows = {
      {"full", "maze_mix", "", 0.750, 0.100, 3.260},
      {"wo_moe", "maze_mix", "", 0.250, 0.050, 17.608},
  };
  return rows;
}

// (UAV, expert) for the full framework on maze_mix.
inline const std::vector<std::vector<double>>& PaperGateWeights() {
  static const std::vector<std::vector<double>> w = {{0.000, 0.026, 0.000, 0.974}, {0.036, 0.065, 0.346, 0.553}};
  return w;
}

inline const PaperRow* FindPaperRow(const std::vector<PaperRow>& table, const std::string& row, const std::string& scenario) {
  for (const PaperRow& r : table) {
    if (row == r.row && scenario == r.scenario) return &r;
  }
  return nullptr;
}

}  // namespace coopnav::detail
