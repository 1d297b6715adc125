// The guided observation (obs.guide, obs.scan, obs.teammates; docs/task.md, "Guided observation"):
// the blocks after index 32 are what their encoders compute from the environment's state, and the
// paper's 33 entries do not change.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/policy.hpp"

using namespace coopnav;

namespace {

TaskConfig GuidedTask() {
  TaskConfig task;
  task.obs.guide.emplace();
  task.obs.scan.emplace();
  task.obs.teammates.emplace();
  return task;
}

}  // namespace

TEST_CASE("obs.guide, obs.scan and obs.teammates append their blocks after the paper's 33", "[task][guided]") {
  const TaskConfig task = ParseTaskConfig(R"({"obs": {"guide": {"lookahead": 3.0}, "scan": {"sectors": 16}, "teammates": {"count": 2}}})",
                                          "test");
  const ObsLayout layout = ObservationLayout(task.obs);
  CHECK(layout.Describe() == ObsLayout::Paper().Describe() + ",guide:4,scan:16,teammates:14");
  CHECK(layout.dim() == 33 + 4 + 16 + 14);
  CHECK(task.obs.guide->lookahead == 3.0);
  // The guide section's defaults are the follower's planner's (NavEnv maps these three onto FollowerPlanner()).
  CHECK(GuideObsConfig{}.cell == FollowerPlanner().cell);
  CHECK(GuideObsConfig{}.lookahead == FollowerPlanner().lookahead);
  CHECK(GuideObsConfig{}.every == FollowerPlanner().every);
  CHECK(task.obs.guide->cell == 0.25);
  // Absent sections are off, and null switches one off in a patch.
  CHECK(ObservationLayout(ParseTaskConfig("{}", "test").obs).is_paper());
  const TaskConfig patched = PatchTaskConfig(task, R"({"obs": {"scan": null}})", "patch");
  CHECK(ObservationLayout(patched.obs).Describe() == ObsLayout::Paper().Describe() + ",guide:4,teammates:14");
  CHECK_THROWS_WITH(ParseTaskConfig(R"({"obs": {"scan": {"sectors": 0}}})", "cfg.json"), Catch::Contains("sectors"));
  SimConfig sim;
  TaskConfig too_fine;
  too_fine.obs.scan = ScanObsConfig{sim.lidar.num_rays + 1};
  CHECK_THROWS_WITH(NavEnv(sim, too_fine), Catch::Contains(std::to_string(sim.lidar.num_rays)));
}

TEST_CASE("The guided blocks hold what their encoders compute from the state, and the first 33 entries are the paper's", "[task][guided]") {
  const SimConfig sim;
  NavEnv paper(sim, TaskConfig{}), guided(sim, GuidedTask());
  const std::string maze = "maze_05";
  paper.Reset(11, maze, 1);
  guided.Reset(11, maze, 1);
  const ObsLayout& layout = guided.obs_layout();
  REQUIRE(layout.dim() == 33 + 4 + kDefaultFineSectors + 7);
  const ObsBlock& guide = *layout.Find("guide");
  const ObsBlock& scan = *layout.Find("scan");
  const ObsBlock& mates = *layout.Find("teammates");
  GreedyPolicy greedy(guided.GoalZScale(guided.current_scenario()));
  Rng rng(1);
  Eigen::MatrixX3d actions;
  std::vector<float> expected(64);
  bool saw_path = false;
  for (int step = 0; step < 60 && !guided.done(); ++step) {
    const MultiAgentObs& o = guided.observations();
    REQUIRE(o.current.cols() == layout.dim());
    REQUIRE(o.history[0].cols() == layout.dim());
    // The paper's entries are the paper environment's, bit for bit: the blocks change no dynamics.
    CHECK(o.current.leftCols(kObsDim) == paper.observations().current);
    for (int i = 0; i < guided.num_agents(); ++i) {
      INFO("step " << step << " agent " << i);
      const float* row = o.current.row(i).data();
      EncodePathGuide(guided.guide()->reading(i), guided.guide()->lookahead(), guided.current_model().scenario().diagonal(),
                      expected.data());
      for (int k = 0; k < guide.size; ++k) CHECK(row[guide.begin + k] == expected[k]);
      saw_path = saw_path || guided.guide()->reading(i).has_path;
      FineLidarProfile(guided.state().lidar_ranges.row(i).data(), sim.lidar.num_rays, sim.lidar.range, scan.size,
                       expected.data());
      for (int k = 0; k < scan.size; ++k) CHECK(row[scan.begin + k] == expected[k]);
      NearestTeammates(i, guided.state().position, guided.state().velocity, 1, TeammateScalesFor(sim), expected.data());
      for (int k = 0; k < mates.size; ++k) CHECK(row[mates.begin + k] == expected[k]);
      for (const ObsBlock* b : {&guide, &scan, &mates})
        for (int k = 0; k < b->size; ++k) {
          CHECK(row[b->begin + k] >= b->low);
          CHECK(row[b->begin + k] <= b->high);
        }
    }
    greedy.Act(o, rng, &actions);
    guided.Step(actions);
    paper.Step(actions);
  }
  CHECK(saw_path);
}

TEST_CASE("The guide block at reset: the look-ahead of a path on the first scan, inside the look-ahead distance", "[task][guided]") {
  NavEnv env(SimConfig{}, GuidedTask());
  env.Reset(3, "maze_02", 0);
  const ObsBlock& guide = *env.obs_layout().Find("guide");
  for (int i = 0; i < env.num_agents(); ++i) {
    const GuideReading& r = env.guide()->reading(i);
    const float* row = env.observations().current.row(i).data() + guide.begin;
    CHECK(r.has_path);
    CHECK(row[3] == 1.0f);
    // |(dx, dy)| / lookahead <= 1, and the remaining length at least the straight horizontal distance.
    CHECK(Eigen::Vector2f(row[0], row[1]).norm() <= 1.0f + 1e-5f);
    const Eigen::Vector2d to_goal = (env.state().goal[i] - env.state().position[i]).head<2>();
    CHECK(r.remaining_length >= to_goal.norm() - 1e-9);
  }
}
