// `coopnav-bench train`: the user-visible throughput of a training run, env steps/s and updates/s
// of a short, fixed run of the real Trainer (coopnav-train's loop), at two shapes:
//   J      data/configs/trials/lidar_log_vertical_polyak_memory_requeue_hold.json, trial J of
//          notebook/notebook.md (K 8, actor width 64, critic 128, 10 updates per 50 env steps, BC):
//          the 25 training episodes after the warm-up, which hold one curriculum evaluation (20
//          episodes) and one checkpoint, as every 25 episodes of such a run do;
//   paper  data/configs/paper.json (K 16, width 128, 4 experts, 50 updates per 50 env steps, BC)
//          with training episodes truncated at 100 steps (train.max_episode_steps): the 5
//          training episodes after the warm-up (500 env steps, 500 updates, no evaluation).
// The warm-up (rl.warmup_steps of uniform actions, no updates) is excluded: timing starts at the
// end of the first episode that completes it. The shares are the Trainer's own timers
// (coopnav/train/trainer.hpp, TrainTiming): env (NavEnv steps of training episodes), acting
// (their batch-1 policy calls), update (MasacLearner::Update), sampling (replay and demo
// minibatches), evaluation (curriculum evaluations), bookkeeping (the rest: replay and demo
// storage, logs, checkpoints). One run per shape (a run is long and deterministic: alternate
// builds for medians); the run directory is a temporary one, removed afterwards.
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <string>

#include "bench/bench.hpp"
#include "coopnav/core/error.hpp"
#include "coopnav/nn/isa.hpp"
#include "coopnav/train/config.hpp"
#include "coopnav/train/trainer.hpp"

namespace coopnav::bench {
namespace {

namespace fs = std::filesystem;

struct TrainShape {
  const char* name;
  const char* config;   // under data/configs
  int timed_episodes;   // after the warm-up
  int max_episode_steps;  // 0: the scenario's horizon
};

nlohmann::json RunShape(const TrainShape& shape, const BenchOptions& options) {
  TrainConfig config = LoadTrainConfig(std::string(COOPNAV_SOURCE_DATA_DIR) + "/configs/" + shape.config);
  config.train.max_episode_steps = shape.max_episode_steps;
  int timed = shape.timed_episodes;
  if (options.quick) {  // a smoke run of the same code: short episodes, a short warm-up
    config.rl.warmup_steps = 200;
    config.train.max_episode_steps = 50;
    config.curriculum.eval_interval = 1000;
    config.train.checkpoint_interval = 1000;
    timed = 2;
  }
  config.train.keep_pass_policies = false;
  const fs::path dir = fs::temp_directory_path() / ("coopnav-bench-train-" + std::string(shape.name) + "-" +
                                                     std::to_string(static_cast<long>(::getpid())));
  fs::remove_all(dir);

  struct Mark {
    double seconds = 0.0;
    long env_steps = 0, updates = 0;
    int episode = 0;
    TrainTiming timing;
  };
  Mark start, end;
  bool started = false, done = false;
  std::atomic<bool> stop{false};
  const auto t0 = std::chrono::steady_clock::now();
  {
    Trainer trainer(config, dir.string());
    auto mark = [&](const TrainEpisodeLog& log) {
      Mark m;
      m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      m.env_steps = log.env_steps;
      m.updates = log.updates;
      m.episode = log.episode;
      m.timing = trainer.timing();
      return m;
    };
    // The callback runs after an episode's row is written and before that episode's evaluation
    // and checkpoint: a window of N episodes from one mark to the next holds the evaluations
    // and checkpoints of N episodes.
    trainer.Run(config.episodes, &stop, [&](const TrainEpisodeLog& log) {
      if (!started && log.env_steps >= config.rl.warmup_steps) {
        start = mark(log);
        started = true;
      } else if (started && !done && log.episode - start.episode >= timed) {
        end = mark(log);
        done = true;
        stop.store(true);  // Run returns at the next step (after this episode's evaluation and checkpoint)
      }
    });
  }
  fs::remove_all(dir);
  COOPNAV_THROW_UNLESS(done, "coopnav-bench train: " << shape.name << ": the run ended before " << timed
                                                     << " episodes after the warm-up");
  const double seconds = end.seconds - start.seconds;
  const TrainTiming& a = start.timing;
  const TrainTiming& b = end.timing;
  const double env = b.env - a.env, acting = b.acting - a.acting, update = b.update - a.update;
  const double sampling = b.sampling - a.sampling, evaluation = b.evaluation - a.evaluation;
  const double bookkeeping = seconds - env - acting - update - sampling - evaluation;
  const long steps = end.env_steps - start.env_steps, updates = end.updates - start.updates;
  return {
      {"config", shape.config},
      {"env_steps_per_s", steps / seconds},
      {"updates_per_s", updates / seconds},
      {"seconds", seconds},
      {"episodes", end.episode - start.episode},
      {"env_steps", steps},
      {"updates", updates},
      {"share", {{"env", env / seconds},
                 {"acting", acting / seconds},
                 {"update", update / seconds},
                 {"sampling", sampling / seconds},
                 {"evaluation", evaluation / seconds},
                 {"bookkeeping", bookkeeping / seconds}}},
      {"ms_per_update", updates > 0 ? 1e3 * update / updates : 0.0},
      {"us_per_team_action", steps > 0 ? 1e6 * acting / steps : 0.0},  // every agent's batch-1 call
      {"max_episode_steps", config.train.max_episode_steps},
  };
}

}  // namespace

nlohmann::json RunTrainBench(const BenchOptions& options) {
  nlohmann::json j;
  for (const TrainShape& s : {TrainShape{"J", "trials/lidar_log_vertical_polyak_memory_requeue_hold.json", 25, 0},
                              TrainShape{"paper", "paper.json", 5, 100}}) {
    j[s.name] = RunShape(s, options);
  }
  j["isa"] = nn::KernelIsa();
  j["repeats"] = 1;
  return {{"train", j}};
}

}  // namespace coopnav::bench
