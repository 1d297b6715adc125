// Who flies a trained UAV, step by step: the policy or the local-optima intervention?
//   example_trajectory_probe CHECKPOINT_OR_RUN_DIR SCENARIO VARIANT [SEED [CANDIDATES_OF_AGENT]]
// Flies one episode of the deterministic policy (intervention as coopnav-eval sets it, from the
// run config's eval.intervention) on one
// pair variant and prints a CSV row per agent and step: position, whether the action was
// overridden, whether the diagnosis triggered, contacts by type (static, agent, dynamic), the
// policy's and the executed horizontal action, the goal distance and the free length of the body
// corridor towards the goal (the intervention's line-of-sight test compares it with the goal
// distance, capped at the LiDAR range).
// A summary per agent (overridden steps, longest override, arrival step) goes to stderr.
// notebook/notebook.md ("Full curriculum", item 14) quotes it for maze_02.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <string>
#include <vector>

#include "coopnav/obs/scan_geometry.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/train/learned_policy.hpp"
#include "coopnav/train/trainer.hpp"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: example_trajectory_probe CHECKPOINT_OR_RUN_DIR SCENARIO VARIANT [SEED [CANDIDATES_OF_AGENT]]\n";
    return 2;
  }
  try {
    const auto number = [](const char* text, const char* what) {
      std::size_t used = 0;
      const std::string s(text);
      const bool digits = !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
      const unsigned long long v = digits ? std::stoull(s, &used) : 0;  // the full seed range of coopnav-eval's records
      if (!digits || used != s.size()) throw std::invalid_argument(std::string(what) + ": expected a non-negative integer, got '" + text + "'");
      return v;
    };
    coopnav::TrainConfig config;
    const auto learner = coopnav::LoadTrainedLearner(argv[1], &config);
    coopnav::LearnedPolicy policy(learner.get(), /*deterministic=*/true);
    config.task.intervention.enabled = config.eval.intervention;
    coopnav::NavEnv env(config.sim, config.task);
    const int sc = env.ScenarioIndex(argv[2]);
    const int variants = static_cast<int>(env.model(sc).variants().size());
    const unsigned long long variant = number(argv[3], "VARIANT");
    if (variant >= static_cast<unsigned long long>(variants)) throw std::invalid_argument("VARIANT: " + std::string(argv[3]) + " >= the scenario's " + std::to_string(variants) + " pair variants");
    const std::uint64_t seed = argc > 4 ? static_cast<std::uint64_t>(number(argv[4], "SEED")) : 100;
    // CANDIDATES_OF_AGENT: print the escape candidates of that agent (stderr) at its overridden steps.
    const int candidates_of = argc > 5 ? static_cast<int>(number(argv[5], "CANDIDATES_OF_AGENT")) : -1;
    const coopnav::MultiAgentObs* obs = &env.Reset(seed, sc, static_cast<int>(variant));
    const int n = env.num_agents();
    policy.Reset(n);
    coopnav::Rng rng(1);
    Eigen::MatrixX3d actions;
    std::vector<int> overridden(n, 0), run(n, 0), longest(n, 0), arrived_at(n, -1);
    std::cout << "step,agent,x,y,z,overridden,triggered,dead_end,arrived,static,agent_contact,dynamic,policy_vx,policy_vy,executed_vx,executed_vy,goal_distance,goal_clearance\n";
    for (int t = 0; !env.done(); ++t) {
      policy.Act(*obs, rng, &actions);
      const coopnav::StepResult& r = env.Step(actions);
      obs = &r.obs;
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d& p = env.state().position[i];
        const bool over = r.info.intervention_active[i];
        overridden[i] += over;
        run[i] = over ? run[i] + 1 : 0;
        longest[i] = std::max(longest[i], run[i]);
        if (r.info.arrived[i] && arrived_at[i] < 0) arrived_at[i] = t;
        std::cout << t << "," << i << "," << p.x() << "," << p.y() << "," << p.z() << "," << over << ","
                  << int(r.info.local_optima_triggered[i]) << "," << int(r.info.dead_end[i]) << ","
                  << int(r.info.arrived[i]) << ",";
        for (int c = 0; c < coopnav::kNumCollisionTypes; ++c) std::cout << int(r.info.collisions[i][c]) << ",";
        std::cout << actions(i, 0) << "," << actions(i, 1) << ","
                  << r.info.executed_actions(i, 0) << "," << r.info.executed_actions(i, 1) << ",";
        const Eigen::Vector3d to_goal = env.state().goal[i] - p;
        const double clearance = coopnav::DirectionalClearance(env.state().lidar_ranges.row(i).data(), config.sim.lidar.num_rays,
                                                               std::atan2(to_goal.y(), to_goal.x()), config.task.intervention.corridor);
        std::cout << to_goal.norm() << "," << clearance << "\n";
      }
      if (candidates_of >= 0 && candidates_of < n && r.info.intervention_active[candidates_of]) {
        const coopnav::EscapeChoice& e = env.escape(candidates_of);
        std::cerr << "step " << t << " agent " << candidates_of << " escape " << env.state().lidar_ranges.cols() << " rays, best " << e.best << ":";
        for (const auto& c : e.candidates)
          std::cerr << " [" << std::lround(c.angle * 180.0 / M_PI) << " deg cl " << c.clearance << " nu " << c.novelty
                    << " pen " << c.penalty << " f " << c.score << "]";
        std::cerr << "\n";
      }
    }
    for (int i = 0; i < n; ++i) {
      std::cerr << "agent " << i << ": " << overridden[i] << " overridden steps, longest override " << longest[i]
                << " steps, " << (arrived_at[i] >= 0 ? "arrived at step " + std::to_string(arrived_at[i]) : std::string("not arrived"))
                << "\n";
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
}
