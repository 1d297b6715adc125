// Built against the installed package by the test suite: load a built-in maze, step it.
#include <coopnav/coopnav.hpp>
#include <iostream>

int main() {
  const coopnav::WorldModel model(coopnav::LoadScenario("maze_01"), coopnav::SimConfig{});
  coopnav::WorldState state = model.MakeState();
  model.Reset(7, 0, &state);
  model.Step(Eigen::MatrixX3d::Zero(model.num_agents(), 3), &state);
  std::cout << "libcoopnav " << coopnav::Version() << ": " << model.scenario().name << " with "
            << model.num_agents() << " agents, step " << state.step << "\n";
  return state.step == 1 ? 0 : 1;
}
