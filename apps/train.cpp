// coopnav-train --config FILE --out RUN_DIR [--seed N] [--episodes N] [--resume]
// Trains the MASAC team with the curriculum of the config (paper Algorithm 1), or the MAPPO
// baseline when the config says "algorithm": "mappo". Ctrl-C (or SIGTERM) saves a checkpoint
// and exits cleanly; --resume continues a run (MASAC or MAPPO) from the newest checkpoint of
// RUN_DIR.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "coopnav/core/error.hpp"
#include "coopnav/train/config.hpp"
#include "coopnav/train/run.hpp"

namespace {
std::atomic<bool> g_stop{false};
extern "C" void OnSignal(int) { g_stop.store(true); }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"coopnav-train: train a cooperative UAV team (MASAC + curriculum)"};
  std::string config_path, out;
  std::int64_t seed = -1;
  int episodes = 0;
  bool resume = false;
  app.add_option("--config", config_path, "training config JSON (e.g. data/configs/quick.json)");
  app.add_option("--out", out, "run directory")->required();
  app.add_option("--seed", seed, "overrides the config's seed")->check(CLI::NonNegativeNumber);
  app.add_option("--episodes", episodes, "overrides the episode budget")->check(CLI::PositiveNumber);
  app.add_flag("--resume", resume, "continue from the newest checkpoint in --out");
  CLI11_PARSE(app, argc, argv);
  try {
    coopnav::ConfigFile config;
    if (!resume) {
      COOPNAV_THROW_UNLESS(!config_path.empty(), "--config is required (unless --resume)");
      config = coopnav::ReadTrainConfigFile(config_path);
    }
    coopnav::TrainRunOptions options;
    options.seed = seed;
    options.episodes = episodes;
    options.resume = resume;
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    const bool tty = isatty(fileno(stderr));
    auto progress = [&](const coopnav::TrainProgress& p) {
      const coopnav::TrainEpisodeLog& l = p.log;
      // Rates count this process's work only (a resumed run starts from the checkpoint's counters).
      const double rate = l.seconds > 0 ? (l.env_steps - p.first_env_steps) / l.seconds : 0.0;
      const int done = l.episode - p.first_episode;
      const double eta_s = done > 0 ? l.seconds / done * (p.budget - l.episode) : 0.0;
      std::ostringstream line;
      line << std::fixed << std::setprecision(2) << "episode " << l.episode << "/" << p.budget << " stage " << l.stage
           << " eta " << l.recent_eta << " xi " << l.recent_xi << " return " << std::setprecision(1) << l.team_return
           << " steps/s " << std::setprecision(0) << rate << " ETA " << eta_s / 60.0 << " min";
      if (tty) {
        std::cerr << "\r" << line.str() << "\033[K" << std::flush;
      } else if (l.episode % 10 == 0) {
        std::cerr << line.str() << "\n";
      }
    };
    const coopnav::TrainRunSummary s = coopnav::TrainFromConfig(config.text, config.source, out, options, &g_stop, progress);
    if (tty) std::cerr << "\n";
    std::cout << (s.interrupted ? "interrupted" : "done") << ": " << s.episodes << " episodes, " << s.env_steps
              << " env steps, " << s.updates << " updates, " << std::fixed << std::setprecision(1) << s.seconds << " s";
    if (s.curriculum) {
      std::cout << "; mastered";
      if (s.mastered.empty()) std::cout << " no stage";
      for (const auto& m : s.mastered) std::cout << " " << m;
      std::cout << (s.finished_curriculum ? " (curriculum complete)" : "");
    }
    std::cout << "\n";
    std::cout << "run directory: " << out << " (policy.safetensors, episodes.csv, events.jsonl)\n";
  } catch (const std::exception& e) {
    std::cerr << "coopnav-train: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
