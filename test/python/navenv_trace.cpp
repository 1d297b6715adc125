// The C++ side of the Python package's bit-for-bit test (test/python/test_parallel_env.py): one
// NavEnv episode driven by actions read from a file, every observation, reward and info field of
// every step printed as C hex floats (%a), so the test compares bits, not rounded decimals.
//
//   coopnav_navenv_trace SCENARIO SIM.json TASK.json SEED VARIANT ACTIONS.txt
//
// The episode's seed is SplitMix64(SEED), the first episode of coopnav-eval --seed SEED (and of
// coopnav.ParallelEnv.reset(seed=SEED)). ACTIONS.txt: one line per step of N*3 numbers (strtod, so
// hex floats are exact). Stops when the episode ends or the actions run out.
// Output: "reset" and then "step" lines of space-separated fields, in this order:
//   obs (N, K, d_obs) | step only: reward team_reward agent_rewards(N) terminated(N) truncated(N) done
//   reward_terms(N, terms) team_terms collisions(N, 3) arrived(N) intervention(N) triggered(N)
//   dead_end(N) local_optima(N, 5) executed(N, 3) proposed(N, 3) safety corrected(N) feasible(N)
//   correction(N)
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/task/config.hpp"
#include "coopnav/task/nav_env.hpp"

namespace {

void Put(double v) { std::printf(" %a", v); }

void PutObs(const coopnav::MultiAgentObs& o) {
  for (const auto& h : o.history)
    for (int t = 0; t < h.rows(); ++t)
      for (int c = 0; c < h.cols(); ++c) Put(h(t, c));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 7) {
    std::cerr << "usage: coopnav_navenv_trace SCENARIO SIM.json TASK.json SEED VARIANT ACTIONS.txt\n";
    return 2;
  }
  try {
    const coopnav::SimConfig sim = coopnav::ParseSimConfig(coopnav::ReadFile(argv[2]), argv[2]);
    const coopnav::TaskConfig task = coopnav::ParseTaskConfig(coopnav::ReadFile(argv[3]), argv[3]);
    std::uint64_t stream = std::strtoull(argv[4], nullptr, 10);
    const int variant = std::atoi(argv[5]);
    coopnav::NavEnv env(sim, task);
    const int scenario = env.ScenarioIndex(argv[1]);
    std::printf("reset");
    PutObs(env.Reset(coopnav::SplitMix64(stream), scenario, variant));
    std::printf("\n");
    const int n = env.num_agents();
    std::ifstream actions_file(argv[6]);
    std::string line;
    Eigen::MatrixX3d actions(n, 3);
    while (!env.done() && std::getline(actions_file, line)) {
      std::istringstream in(line);
      std::string token;
      for (int k = 0; k < 3 * n; ++k) {
        COOPNAV_THROW_UNLESS(in >> token, argv[6] << ": a line has fewer than " << 3 * n << " numbers");
        actions(k / 3, k % 3) = std::strtod(token.c_str(), nullptr);
      }
      const coopnav::StepResult& r = env.Step(actions);
      const coopnav::StepInfo& info = r.info;
      std::printf("step");
      PutObs(r.obs);
      Put(r.reward);
      Put(r.team_reward);
      for (int i = 0; i < n; ++i) Put(r.agent_rewards[i]);
      for (int i = 0; i < n; ++i) Put(r.terminated[i]);
      for (int i = 0; i < n; ++i) Put(r.truncated[i]);
      Put(r.done);
      for (int i = 0; i < n; ++i)
        for (double v : info.reward_terms[i]) Put(v);
      for (double v : info.team_terms) Put(v);
      for (int i = 0; i < n; ++i)
        for (char c : info.collisions[i]) Put(c);
      for (int i = 0; i < n; ++i) Put(info.arrived[i]);
      for (int i = 0; i < n; ++i) Put(info.intervention_active[i]);
      for (int i = 0; i < n; ++i) Put(info.local_optima_triggered[i]);
      for (int i = 0; i < n; ++i) Put(info.dead_end[i]);
      for (int i = 0; i < n; ++i) {
        const coopnav::LocalOptimaFlags& f = info.local_optima[i];
        for (bool b : {f.hover, f.repeat, f.block, f.wander, f.stall}) Put(b);
      }
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) Put(info.executed_actions(i, c));
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) Put(info.proposed_actions(i, c));
      for (int i = 0; i < n; ++i) Put(info.safety[i].corrected);
      for (int i = 0; i < n; ++i) Put(info.safety[i].feasible);
      for (int i = 0; i < n; ++i) Put(info.safety[i].correction);
      std::printf("\n");
    }
  } catch (const std::exception& e) {
    std::cerr << "coopnav_navenv_trace: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
