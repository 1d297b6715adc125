// The replay recorder against the environment it watches, and the page writer's output.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <unistd.h>

#include "coopnav/core/error.hpp"
#include "coopnav/obs/layout.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/policy.hpp"
#include "coopnav/task/replay.hpp"
#include "coopnav/task/rollout.hpp"

using namespace coopnav;

namespace {

// Greedy actions with a made-up gate that changes every step, to check which gate a frame keeps.
class GatedGreedy : public Policy {
 public:
  explicit GatedGreedy(double z_scale) : greedy_(z_scale) {}
  std::string name() const override { return "gated-greedy"; }
  void Reset(int n) override { calls_ = 0; }
  void Act(const MultiAgentObs& obs, Rng& rng, Eigen::MatrixX3d* actions) override {
    greedy_.Act(obs, rng, actions);
    gate_.setConstant(obs.num_agents(), 3, 0.0);
    for (int i = 0; i < obs.num_agents(); ++i) gate_(i, (calls_ + i) % 3) = 1.0;
    ++calls_;
  }
  const Eigen::MatrixXd* gate_weights() const override { return &gate_; }

 private:
  GreedyPolicy greedy_;
  Eigen::MatrixXd gate_;
  int calls_ = 0;
};

// The JSON inside <script id="replay-data" ...>...</script>.
nlohmann::json EmbeddedData(const std::string& page) {
  const std::string open = "<script id=\"replay-data\" type=\"application/json\">";
  const std::size_t a = page.find(open);
  REQUIRE(a != std::string::npos);
  const std::size_t b = page.find("</script>", a);
  REQUIRE(b != std::string::npos);
  return nlohmann::json::parse(page.substr(a + open.size(), b - a - open.size()));
}

std::size_t Count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("ReplayRecorder keeps every step's state, LiDAR, omega and gate as the environment had them",
          "[task][replay]") {
  SimConfig sim;
  sim.max_steps = 80;  // maze_07's moving boxes move within this
  NavEnv env(sim, TaskConfig{});
  const int maze = env.ScenarioIndex("maze_07");
  REQUIRE(!env.model(maze).scenario().moving.empty());
  GatedGreedy policy(env.GoalZScale(maze));
  ReplayOptions options;
  options.ray_stride = 7;
  ReplayRecorder recorder(options);
  Rng rng(5);
  Eigen::MatrixX3d actions;
  const MultiAgentObs* obs = &env.Reset(11, maze, 1);
  policy.Reset(env.num_agents());
  recorder.BeginEpisode(env, policy.name(), 11);
  std::vector<Eigen::MatrixXd> gates, omegas;
  std::vector<WorldState> states{env.state()};
  std::vector<StepInfo> infos;
  while (!env.done()) {
    policy.Act(*obs, rng, &actions);
    recorder.RecordDecision(*obs, policy.gate_weights());
    gates.push_back(*policy.gate_weights());
    omegas.push_back(obs->current.middleCols<kObsOmegaSize>(kObsOmegaBegin).cast<double>());
    const StepResult& r = env.Step(actions);
    recorder.RecordStep(env, r);
    states.push_back(env.state());
    infos.push_back(r.info);
    obs = &r.obs;
  }
  const Replay& replay = recorder.replay();
  REQUIRE(replay.episodes.size() == 1);
  REQUIRE(replay.scenes.size() == 1);
  CHECK(replay.scenes[0].name == "maze_07");
  CHECK(replay.policy == "gated-greedy");
  const EpisodeTrace& e = replay.episodes[0];
  CHECK(e.variant == env.model(maze).variants()[1].id);
  REQUIRE(e.steps() == env.state().step);
  REQUIRE(e.steps() == 80);
  const int n = env.num_agents();
  const int kept = (sim.lidar.num_rays + 6) / 7;
  bool moved = false;
  for (int t = 0; t <= e.steps(); ++t) {
    const ReplayFrame& f = e.frames[t];
    const WorldState& s = states[t];
    REQUIRE(f.position.size() == static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) CHECK(f.position[i] == s.position[i]);
    REQUIRE(f.moving_center.size() == s.moving_center.size());
    for (std::size_t m = 0; m < s.moving_center.size(); ++m) CHECK(f.moving_center[m] == s.moving_center[m]);
    moved = moved || f.moving_center[0] != e.frames[0].moving_center[0];
    REQUIRE(f.lidar_ranges.cols() == kept);
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < kept; ++k) CHECK(f.lidar_ranges(i, k) == s.lidar_ranges(i, 7 * k));
    CHECK(f.lidar_sectors == s.lidar_sectors);
    if (t == 0) {
      CHECK(f.control.empty());
      continue;
    }
    // Frame t holds the decision taken at frame t - 1.
    CHECK(f.gate == gates[t - 1]);
    CHECK(f.omega == omegas[t - 1]);
    const StepInfo& info = infos[t - 1];
    for (int i = 0; i < n; ++i) {
      CHECK(((f.control[i] & kReplayOverride) != 0) == (info.intervention_active[i] != 0));
      CHECK(((f.control[i] & kReplayArrived) != 0) == (info.arrived[i] != 0));
      for (int c = 0; c < kNumCollisionTypes; ++c) CHECK(((f.collisions[i] >> c) & 1u) == (info.collisions[i][c] ? 1u : 0u));
      CHECK(f.reward_terms[i] == info.reward_terms[i]);
    }
  }
  CHECK(moved);
}

TEST_CASE("RunRollouts fills the replay recorder: one trace per episode, flags summing to the episode records",
          "[task][replay]") {
  // Greedy on maze_01 grazes walls and gets overridden in the first variant; the safety filter
  // corrects some commands. Every count below is also in the episode record, counted apart.
  TaskConfig task;
  task.safety.enabled = true;
  SimConfig sim;
  sim.max_steps = 200;
  NavEnv env(sim, task);
  const int maze = env.ScenarioIndex("maze_01");
  const auto greedy = MakeScriptedPolicy("greedy", env.GoalZScale(maze));
  ReplayRecorder recorder;
  const RolloutReport report = RunRollouts(&env, maze, greedy.get(), 3, 7, -1, &recorder);
  const Replay& replay = recorder.replay();
  REQUIRE(replay.episodes.size() == 3);
  CHECK(replay.scenes.size() == 1);
  CHECK(replay.safety);
  CHECK(replay.intervention);
  int overrides = 0, corrected = 0;
  for (int ep = 0; ep < 3; ++ep) {
    const EpisodeRecord& rec = report.records[ep].record;
    const EpisodeTrace& e = replay.episodes[ep];
    CHECK(e.seed == report.records[ep].seed);
    CHECK(e.variant == rec.variant);
    REQUIRE(e.steps() == rec.steps);
    for (std::size_t i = 0; i < rec.intervention_steps.size(); ++i) {
      int o = 0, s = 0, c = 0;
      for (int t = 1; t <= e.steps(); ++t) {
        o += (e.frames[t].control[i] & kReplayOverride) ? 1 : 0;
        s += (e.frames[t].control[i] & kReplaySafetyCorrected) ? 1 : 0;
        for (int k = 0; k < kNumCollisionTypes; ++k) c += (e.frames[t].collisions[i] >> k) & 1u;
      }
      CHECK(o == rec.intervention_steps[i]);
      CHECK(s == rec.safety_steps[i]);
      CHECK(c == rec.collisions[i]);
      overrides += o;
      corrected += s;
    }
    // The last frame is where the episode ended.
    for (std::size_t i = 0; i < rec.terminal_distance.size(); ++i)
      CHECK((e.goal[i] - e.frames.back().position[i]).norm() == Approx(rec.terminal_distance[i]));
  }
  CHECK(overrides > 0);
  CHECK(corrected > 0);
}

TEST_CASE("ReplayHtml embeds the trace as JSON with the page's data attributes", "[task][replay]") {
  SimConfig sim;
  sim.max_steps = 30;
  NavEnv env(sim, TaskConfig{});
  const int maze = env.ScenarioIndex("maze_mix");
  const auto greedy = MakeScriptedPolicy("greedy", env.GoalZScale(maze));
  ReplayRecorder recorder;
  const RolloutReport report = RunRollouts(&env, maze, greedy.get(), 2, 3, -1, &recorder);
  const Replay& replay = recorder.replay();
  const std::string page = ReplayHtml(replay, ReplayTitle(report, 3));
  CHECK(page.rfind("<!DOCTYPE html>", 0) == 0);
  CHECK(page.find("@COOPNAV_REPLAY") == std::string::npos);
  // The test hooks docs/replay.md promises.
  const std::size_t body = page.find("<body ");
  REQUIRE(body != std::string::npos);
  const std::string body_tag = page.substr(body, page.find('>', body) - body);
  for (const char* attribute : {"data-episodes=", "data-steps=", "data-episode=", "data-step="})
    CHECK(body_tag.find(attribute) != std::string::npos);
  CHECK(page.find("location.hash") != std::string::npos);
  // No network access at view time.
  CHECK(page.find("http://") == std::string::npos);
  CHECK(page.find("https://") == std::string::npos);

  const nlohmann::json j = EmbeddedData(page);
  CHECK(j["format"] == "coopnav-replay/1");
  CHECK(j["policy"] == "greedy");
  REQUIRE(j["episodes"].size() == 2);
  REQUIRE(j["scenes"].size() == 1);
  CHECK(j["scenes"][0]["boxes"].size() == replay.scenes[0].boxes.size());
  CHECK(j["scenes"][0]["moving"].size() == replay.scenes[0].moving.size());
  CHECK(j["reward_terms"].size() == static_cast<std::size_t>(kNumRewardTerms));
  for (int ep = 0; ep < 2; ++ep) {
    const nlohmann::json& e = j["episodes"][ep];
    const EpisodeTrace& trace = replay.episodes[ep];
    const int steps = trace.steps();
    const int n = static_cast<int>(trace.goal.size());
    CHECK(e["steps"] == steps);
    CHECK(e["seed"] == std::to_string(trace.seed));
    for (const char* frames : {"pos", "mov", "rays", "sec"}) CHECK(e[frames].size() == static_cast<std::size_t>(steps + 1));
    for (const char* per_step : {"ctl", "col", "omega", "terms", "team", "r"}) CHECK(e[per_step].size() == static_cast<std::size_t>(steps));
    CHECK(e["experts"] == 0);
    CHECK(!e.contains("gate"));
    CHECK(!e.contains("corr"));  // the safety filter was off
    for (int t = 0; t <= steps; ++t)
      for (int i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k)
          CHECK(std::abs(e["pos"][t][3 * i + k].get<double>() - trace.frames[t].position[i][k]) <= 0.0005 + 1e-12);
    for (int t = 1; t <= steps; ++t)
      for (int i = 0; i < n; ++i) CHECK(e["ctl"][t - 1][i].get<unsigned>() == trace.frames[t].control[i]);
  }
}

TEST_CASE("ReplayHtml keeps hostile text inside its script elements", "[task][replay]") {
  NavEnv env;
  Scenario s = LoadScenario("maze_01");
  s.name = "maze </script><script>alert(1)</script> <!--";
  const int maze = env.AddScenario(s);
  const auto greedy = MakeScriptedPolicy("greedy", env.GoalZScale(maze));
  ReplayRecorder recorder;
  RunRollouts(&env, maze, greedy.get(), 1, 1, -1, &recorder);
  const std::string page = ReplayHtml(recorder.replay(), "title </script> too");
  // The template's own three script elements end, and nothing else does.
  CHECK(Count(page, "</script") == 3);
  CHECK(Count(page, "<!--") == 1);  // the template's header comment
  CHECK(EmbeddedData(page)["scenes"][0]["name"] == s.name);
}

TEST_CASE("WriteReplayPage: an unwritable path is an Error naming it and leaves no file", "[task][replay]") {
  SimConfig sim;
  sim.max_steps = 5;
  NavEnv env(sim, TaskConfig{});
  const int maze = env.ScenarioIndex("maze_01");
  const auto greedy = MakeScriptedPolicy("greedy", env.GoalZScale(maze));
  ReplayRecorder recorder;
  RunRollouts(&env, maze, greedy.get(), 1, 1, -1, &recorder);
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("coopnav_replay_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "existing_directory");
  const std::string missing = (dir / "no_such_dir" / "out.html").string();
  const std::string directory = (dir / "existing_directory").string();
  for (const std::string& path : {missing, directory}) {
    INFO(path);
    try {
      WriteReplayPage(path, recorder.replay(), "t");
      FAIL("no error");
    } catch (const Error& e) {
      CHECK(std::string(e.what()).find(path) != std::string::npos);
    }
  }
  CHECK(!fs::exists(missing));
  CHECK(fs::is_directory(directory));
  int left = 0;
  for (const auto& entry : fs::directory_iterator(dir)) left += entry.path().filename() != "existing_directory";
  CHECK(left == 0);  // no temporary file left behind
  const std::string good = (dir / "ok.html").string();
  WriteReplayPage(good, recorder.replay(), "t");
  CHECK(fs::file_size(good) > 1000);
  fs::remove_all(dir);
  CHECK_THROWS_AS(ReplayHtml(Replay{}, "empty"), Error);
}
