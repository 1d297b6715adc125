// libFuzzer target: the scenario loader. When the input parses, the world is built (FCL objects,
// LiDAR) and stepped a few times with zero actions, so whatever the loader accepts is checked to
// be simulable too.
#include <Eigen/Core>

#include "coopnav/env/config.hpp"
#include "coopnav/env/scenario.hpp"
#include "coopnav/env/world.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  COOPNAV_FUZZ_GUARD({
    coopnav::Scenario scenario = coopnav::ParseScenario(text, "fuzz.json");
    const coopnav::WorldModel model(std::move(scenario), coopnav::SimConfig{});
    coopnav::WorldState state = model.MakeState();
    const int variants = static_cast<int>(model.scenario().Variants().size());
    model.Reset(/*seed=*/1, /*variant=*/static_cast<int>(size % static_cast<std::size_t>(variants)), &state);
    const Eigen::MatrixX3d zero = Eigen::MatrixX3d::Zero(model.num_agents(), 3);
    for (int i = 0; i < 4 && !state.done; ++i) model.Step(zero, &state);
  })
  return 0;
}
