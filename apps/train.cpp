// coopnav-train --config FILE --out RUN_DIR [--seed N] [--episodes N] [--resume]
// Trains the MASAC team with the curriculum of the config (paper Algorithm 1). Ctrl-C saves a
// checkpoint and exits cleanly; --resume continues from the newest checkpoint of RUN_DIR.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/train/mappo_trainer.hpp"
#include "coopnav/train/trainer.hpp"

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
    // MAPPO runs ("algorithm": "mappo") have their own on-policy trainer.
    const std::string config_file = resume ? out + "/config.json" : config_path;
    if (!config_file.empty() && std::filesystem::exists(config_file) &&
        coopnav::TrainConfigAlgorithm(coopnav::ReadFile(config_file), config_file) == "mappo") {
      COOPNAV_THROW_UNLESS(!resume, out << ": --resume is not supported for MAPPO runs; start a new run");
      coopnav::MappoTrainConfig mc = coopnav::LoadMappoTrainConfig(config_file);
      if (seed >= 0) mc.seed = static_cast<std::uint64_t>(seed);
      if (episodes > 0) mc.episodes = episodes;
      std::signal(SIGINT, OnSignal);
      std::signal(SIGTERM, OnSignal);
      coopnav::MappoTrainer trainer(mc, out);
      const coopnav::MappoTrainSummary s = trainer.Run(mc.episodes, &g_stop, [&](const coopnav::MappoEpisodeLog& l) {
        if (l.episode % 10 == 0)
          std::cerr << "episode " << l.episode << "/" << mc.episodes << " " << l.scenario << " eta " << l.recent_eta
                    << " xi " << l.recent_xi << " return " << l.team_return << " updates " << l.updates << "\n";
      });
      std::cout << (s.interrupted ? "interrupted" : "done") << ": " << s.episodes << " episodes, " << s.env_steps
                << " env steps, " << s.updates << " updates, " << s.seconds << " s\n"
                << "run directory: " << out << " (policy.safetensors, episodes.csv, events.jsonl)\n";
      return 0;
    }
    coopnav::TrainConfig config;
    if (resume) {
      // A resumed run keeps the config it was started with (only the budget may grow).
      COOPNAV_THROW_UNLESS(std::filesystem::exists(out + "/config.json"), out << ": no config.json to resume from");
      config = coopnav::LoadTrainConfig(out + "/config.json");
    } else {
      COOPNAV_THROW_UNLESS(!config_path.empty(), "--config is required (unless --resume)");
      config = coopnav::LoadTrainConfig(config_path);
      if (seed >= 0) config.seed = static_cast<std::uint64_t>(seed);
    }
    if (episodes > 0) config.episodes = episodes;
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    coopnav::Trainer trainer(config, out);
    if (resume) trainer.Resume();
    const bool tty = isatty(fileno(stderr));
    const int budget = config.episodes;
    // Rates count this process's work only (a resumed run starts from the checkpoint's counters).
    const long start_steps = trainer.env_steps();
    const int start_episode = trainer.episode();
    auto progress = [&](const coopnav::EpisodeLog& l) {
      const double rate = l.seconds > 0 ? (l.env_steps - start_steps) / l.seconds : 0.0;
      const int done = l.episode - start_episode;
      const double eta_s = done > 0 ? l.seconds / done * (budget - l.episode) : 0.0;
      std::ostringstream line;
      line << std::fixed << std::setprecision(2) << "episode " << l.episode << "/" << budget << " stage " << l.stage
           << " eta " << l.recent_eta << " xi " << l.recent_xi << " return " << std::setprecision(1) << l.team_return
           << " steps/s " << std::setprecision(0) << rate << " ETA " << eta_s / 60.0 << " min";
      if (tty) {
        std::cerr << "\r" << line.str() << "\033[K" << std::flush;
      } else if (l.episode % 10 == 0) {
        std::cerr << line.str() << "\n";
      }
    };
    const coopnav::TrainSummary s = trainer.Run(config.episodes, &g_stop, progress);
    if (tty) std::cerr << "\n";
    std::cout << (s.interrupted ? "interrupted" : "done") << ": " << s.episodes << " episodes, " << s.env_steps
              << " env steps, " << s.updates << " updates, " << std::fixed << std::setprecision(1) << s.seconds << " s; mastered";
    for (const auto& m : s.mastered) std::cout << " " << m;
    std::cout << (s.finished_curriculum ? " (curriculum complete)" : "") << "\n";
    std::cout << "run directory: " << out << " (policy.safetensors, episodes.csv, events.jsonl)\n";
  } catch (const std::exception& e) {
    std::cerr << "coopnav-train: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
