// The tiny training setup of the trainer tests: a small open arena with short episodes and a
// tiny learner, so a whole run takes about a second.
#pragma once

#include <filesystem>
#include <string>

#include "coopnav/core/io.hpp"
#include "coopnav/train/config.hpp"

namespace coopnav::test {

inline std::string TempDir(const std::string& name) {
  const std::string d = std::string(COOPNAV_BINARY_DIR) + "/test_runs/" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// `dir`/tiny_arena.json is written and is the only curriculum stage.
inline TrainConfig TinyConfig(const std::string& dir) {
  const std::string scenario = dir + "/tiny_arena.json";
  WriteFileAtomic(scenario, R"({"name":"tiny","type":"basic","bounds":{"min":[0,0,0],"max":[12,12,3]},"max_steps":40,
    "obstacles":[{"box":{"center":[6,6,1.5],"size":[1,1,3]}}],
    "pairs":[{"starts":[[2,3],[2,9]],"goals":[[10,3],[10,9]]},{"starts":[[3,2],[9,2]],"goals":[[3,10],[9,10]]}]})");
  TrainConfig c;
  c.seed = 7;
  c.episodes = 6;
  c.task.obs.history = 4;
  c.rl.window = 4;
  c.rl.hidden = 16;
  c.rl.critic_hidden = 16;
  c.rl.num_experts = 2;
  c.rl.warmup_steps = 60;
  c.rl.update_interval = 20;
  c.rl.updates_per_interval = 2;
  c.rl.batch_size = 16;
  c.rl.bc_batch_size = 8;
  c.rl.replay_capacity = 1000;
  c.rl.coop_capacity = 400;
  c.rl.scenario_quota = 400;
  c.rl.pair_quota = 200;
  c.rl.ind_capacity = 200;
  c.curriculum.stages = {scenario};
  c.curriculum.eval_interval = 3;
  c.curriculum.eval_episodes = 2;
  c.curriculum.prefill_episodes = 1;
  c.train.checkpoint_interval = 100;
  return c;
}

}  // namespace coopnav::test
