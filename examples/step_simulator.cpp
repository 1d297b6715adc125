// The smallest useful program: load a built-in maze, fly both UAVs straight at their goals for
// one episode, and print what happened.
#include <coopnav/coopnav.hpp>
#include <iostream>

int main(int argc, char** argv) {
  const std::string scenario = argc > 1 ? argv[1] : "maze_01";
  try {
    const coopnav::WorldModel model(coopnav::LoadScenario(scenario), coopnav::SimConfig{});
    coopnav::WorldState state = model.MakeState();
    model.Reset(/*seed=*/1, /*variant=*/0, &state);
    Eigen::MatrixX3d actions(model.num_agents(), 3);
    while (!state.done) {
      for (int i = 0; i < model.num_agents(); ++i) {
        // Straight at the goal, full speed, holding altitude.
        Eigen::Vector3d to_goal = state.goal[i] - state.position[i];
        to_goal.z() = 0;
        actions.row(i) = (to_goal.normalized()).transpose();
      }
      model.Step(actions, &state);
    }
    std::cout << scenario << ": " << state.step << " steps\n";
    for (int i = 0; i < model.num_agents(); ++i) {
      std::cout << "  agent " << i << ": " << (state.arrived[i] ? "arrived" : "did not arrive") << ", distance to goal "
                << (state.goal[i] - state.position[i]).norm() << " m, collisions static/agent/dynamic "
                << state.collision_count[i][0] << "/" << state.collision_count[i][1] << "/" << state.collision_count[i][2] << "\n";
    }
  } catch (const coopnav::Error& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
  return 0;
}
