// Where does a trained team touch the static world: walls, or the floor and ceiling?
//   example_collision_probe CHECKPOINT_OR_RUN_DIR SCENARIO [EPISODES]
// Flies the deterministic policy (intervention as coopnav-eval sets it) over the pair variants
// and counts static contact events by place: within 0.45 m of the floor or ceiling of the
// flight volume, or elsewhere (walls, obstacles, the boundary); agent-agent events too.
// notebook/notebook.md ("Full curriculum") quotes its output for the maze_02 checkpoints.
#include <iostream>
#include <string>

#include "coopnav/task/nav_env.hpp"
#include "coopnav/train/learned_policy.hpp"
#include "coopnav/train/trainer.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: example_collision_probe CHECKPOINT_OR_RUN_DIR SCENARIO [EPISODES]\n";
    return 2;
  }
  try {
    coopnav::TrainConfig config;
    const auto learner = coopnav::LoadTrainedLearner(argv[1], &config);
    coopnav::LearnedPolicy policy(learner.get(), /*deterministic=*/true);
    config.task.intervention.enabled = config.eval.intervention;  // as coopnav-eval flies it
    coopnav::NavEnv env(config.sim, config.task);
    const int sc = env.ScenarioIndex(argv[2]);
    const int episodes = argc > 3 ? std::stoi(argv[3]) : 20;
    const coopnav::Scenario& s = env.model(sc).scenario();
    const int variants = static_cast<int>(env.model(sc).variants().size());
    constexpr double kVerticalBand = 0.45;  // m from the floor or ceiling
    int wall = 0, vertical = 0, floor = 0, agent = 0, agent_arrived = 0;
    // Contact runs: consecutive steps of one agent in static contact. Their number, length and
    // the speed at the step before the run started say whether UAVs graze or press.
    int runs = 0, run_steps = 0, long_runs = 0, overridden_runs = 0, after_override_runs = 0;
    double entry_speed = 0.0, entry_range = 0.0;
    Eigen::MatrixX3d actions;
    for (int e = 0; e < episodes; ++e) {
      const coopnav::MultiAgentObs* obs = &env.Reset(100 + e, sc, e % variants);
      policy.Reset(env.num_agents());
      coopnav::Rng rng(1);
      std::vector<int> run(env.num_agents(), 0);
      std::vector<int> since_override(env.num_agents(), 1000);  // steps since the last overridden step
      std::vector<double> speed(env.num_agents(), 0.0), nearest(env.num_agents(), 0.0);
      const auto close_run = [&](int i) {
        if (run[i] >= 10) ++long_runs;
        run[i] = 0;
      };
      while (!env.done()) {
        policy.Act(*obs, rng, &actions);
        const coopnav::StepResult& r = env.Step(actions);
        obs = &r.obs;
        for (int i = 0; i < env.num_agents(); ++i) {
          const double z = env.state().position[i].z();
          const bool contact = r.info.collisions[i][static_cast<int>(coopnav::CollisionType::kStatic)];
          if (contact) {
            if (run[i] == 0) {
              ++runs;
              entry_speed += speed[i];
              entry_range += nearest[i];
              if (r.info.intervention_active[i]) ++overridden_runs;
              else if (since_override[i] <= 5) ++after_override_runs;
            }
            ++run[i];
            ++run_steps;
          } else if (run[i] > 0) {
            close_run(i);
          }
          since_override[i] = r.info.intervention_active[i] ? 0 : since_override[i] + 1;
          speed[i] = env.state().velocity[i].norm();
          nearest[i] = env.state().lidar_ranges.row(i).minCoeff();
          if (contact) {
            const bool v = z < s.bounds_min.z() + kVerticalBand || z > s.bounds_max.z() - kVerticalBand;
            ++(v ? vertical : wall);
            if (v && z < s.bounds_min.z() + kVerticalBand) ++floor;
          }
          if (r.info.collisions[i][static_cast<int>(coopnav::CollisionType::kAgent)]) {
            ++agent;
            // With an arrived UAV: it hovers where it arrived and is an obstacle for the others.
            for (int j = 0; j < env.num_agents(); ++j)
              if (j != i && env.state().arrived[j]) {
                ++agent_arrived;
                break;
              }
          }
        }
      }
      for (int i = 0; i < env.num_agents(); ++i) close_run(i);
    }
    std::cout << s.name << ", " << episodes << " episodes: static contact events at walls " << wall
              << ", at floor or ceiling " << vertical << " (floor " << floor << "); agent-agent events " << agent << " (" << agent_arrived << " with an arrived UAV)\n"
              << "static contact runs " << runs << " (" << overridden_runs << " begun while overridden, " << after_override_runs
              << " within 5 steps after an override), mean length "
              << (runs ? static_cast<double>(run_steps) / runs : 0.0) << " steps, " << long_runs
              << " of 10+ steps; mean speed the step before a run " << (runs ? entry_speed / runs : 0.0)
              << " m/s, mean nearest LiDAR range then " << (runs ? entry_range / runs : 0.0) << " m\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
}
