#include <catch2/catch.hpp>

#include <map>

#include "coopnav/core/error.hpp"
#include "coopnav/train/curriculum.hpp"

using namespace coopnav;

namespace {
Curriculum ThreeStages(bool safety = true, CurriculumConfig::Reinstate reinstate = CurriculumConfig::Reinstate::kInOrder) {
  CurriculumConfig c;
  c.stages = {"a", "b", "c"};
  c.safety_condition = safety;
  c.reinstate = reinstate;
  return Curriculum(c, {StageThresholds{0.8, 0.2}, StageThresholds{0.75, 0.4}, StageThresholds{0.8, 0.2}});
}
// A scripted evaluator: fixed results per stage; records the calls.
struct Script {
  std::map<int, StageEvaluation> results;
  std::vector<int> calls;
  Curriculum::Evaluate Fn() {
    return [this](int s) {
      calls.push_back(s);
      return results.at(s);
    };
  }
};
}  // namespace

TEST_CASE("The curriculum advances only when both conditions hold", "[train][curriculum]") {
  Curriculum c = ThreeStages();
  Script script;
  // High success but too many collisions: blocked by the safety condition.
  auto e = c.OnEvaluation({0.9, 0.3}, script.Fn());
  CHECK_FALSE(e.passed);
  CHECK(c.current_stage() == 0);
  // Safe but not successful enough.
  e = c.OnEvaluation({0.7, 0.0}, script.Fn());
  CHECK_FALSE(e.passed);
  // Exactly on the thresholds passes (eta >= 0.8, xi <= 0.2).
  e = c.OnEvaluation({0.8, 0.2}, script.Fn());
  CHECK(e.passed);
  CHECK(c.current_stage() == 1);
  CHECK(c.mastered() == std::vector<int>{0});
  CHECK(e.prefill == std::vector<int>{0});
  // Stage b has its own thresholds (0.75 / 0.40), like maze_04.
  script.results[0] = {0.9, 0.1};
  e = c.OnEvaluation({0.75, 0.40}, script.Fn());
  CHECK(e.passed);
  CHECK(script.calls == std::vector<int>{0});  // retrospective over the previously mastered stage
}

TEST_CASE("Without the safety condition collisions do not block advancing", "[train][curriculum]") {
  Curriculum c = ThreeStages(/*safety=*/false);
  Script script;
  CHECK(c.OnEvaluation({0.9, 0.9}, script.Fn()).passed);
}

TEST_CASE("Retrospective failures are reinstated in curriculum order and not prefilled", "[train][curriculum]") {
  Curriculum c = ThreeStages();
  Script script;
  c.OnEvaluation({1.0, 0.0}, script.Fn());  // a mastered
  script.results[0] = {1.0, 0.0};
  c.OnEvaluation({1.0, 0.0}, script.Fn());  // b mastered; a re-checked and fine
  REQUIRE(c.mastered() == std::vector<int>{0, 1});
  REQUIRE(c.current_stage() == 2);
  // c passes, but a has been forgotten: a goes back in the queue, ahead of nothing else.
  script.results[0] = {0.5, 0.0};
  script.results[1] = {0.9, 0.1};
  const auto e = c.OnEvaluation({0.9, 0.0}, script.Fn());
  CHECK(e.passed);
  CHECK(e.retrospective == std::vector<int>{0, 1});
  CHECK(e.reinstated == std::vector<int>{0});
  CHECK(c.current_stage() == 0);
  CHECK(c.queue() == std::vector<int>{0});
  CHECK(c.mastered() == std::vector<int>{1, 2});
  CHECK(e.prefill == std::vector<int>{1, 2});
  // Mastering a again finishes the curriculum.
  script.results[2] = {1.0, 0.0};
  c.OnEvaluation({1.0, 0.0}, script.Fn());
  CHECK(c.finished());
  CHECK(c.current_stage() == -1);
}

TEST_CASE("With reinstate \"end\" a forgotten stage is retrained after the stages still queued", "[train][curriculum]") {
  Curriculum c = ThreeStages(true, CurriculumConfig::Reinstate::kEnd);
  Script script;
  c.OnEvaluation({1.0, 0.0}, script.Fn());  // a mastered
  // b passes, but a has been forgotten: training still advances to c, and a waits behind it.
  script.results[0] = {1.0, 0.5};
  const auto e = c.OnEvaluation({0.8, 0.2}, script.Fn());
  CHECK(e.passed);
  CHECK(e.reinstated == std::vector<int>{0});
  CHECK(e.next_stage == 2);
  CHECK(c.queue() == std::vector<int>{2, 0});
  CHECK(c.mastered() == std::vector<int>{1});
  CHECK(e.prefill == std::vector<int>{1});
  // c passes and b is forgotten now: a is next, b goes behind it.
  script.results[1] = {0.7, 0.0};
  const auto e2 = c.OnEvaluation({0.9, 0.1}, script.Fn());
  CHECK(e2.reinstated == std::vector<int>{1});
  CHECK(c.queue() == std::vector<int>{0, 1});
  CHECK(c.current_stage() == 0);
  // a and b won back with every re-check passing: finished.
  script.results = {{0, {1.0, 0.0}}, {1, {1.0, 0.0}}, {2, {1.0, 0.0}}};
  c.OnEvaluation({1.0, 0.0}, script.Fn());
  CHECK(c.current_stage() == 1);
  c.OnEvaluation({1.0, 0.0}, script.Fn());
  CHECK(c.finished());
  CHECK(c.mastered() == std::vector<int>{2, 0, 1});
  // A saved out-of-order queue is valid in this mode only.
  Curriculum restored = ThreeStages(true, CurriculumConfig::Reinstate::kEnd);
  restored.Restore({1}, {2, 0});
  CHECK(restored.current_stage() == 2);
  Curriculum in_order = ThreeStages();
  REQUIRE_THROWS_AS(in_order.Restore({1}, {2, 0}), Error);
  // The startup check of a restored run queues its failures behind the rest as well.
  Script failing;
  failing.results[1] = {0.5, 0.0};
  const auto startup = restored.StartupEvaluation(failing.Fn());
  CHECK(startup.reinstated == std::vector<int>{1});
  CHECK(restored.queue() == std::vector<int>{2, 0, 1});
  CHECK(restored.current_stage() == 2);
}

TEST_CASE("History mixing draws mastered stages with probability p_hist", "[train][curriculum]") {
  Curriculum c = ThreeStages();
  Rng rng(4);
  CHECK(c.NextEpisodeStage(rng) == 0);  // nothing mastered yet: always the current stage
  Script script;
  script.results[0] = {1.0, 0.0};
  c.OnEvaluation({1.0, 0.0}, script.Fn());
  c.OnEvaluation({1.0, 0.0}, script.Fn());  // mastered {0, 1}, current 2
  int history = 0, from0 = 0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const int s = c.NextEpisodeStage(rng);
    history += s != 2;
    from0 += s == 0;
  }
  CHECK(history / double(n) == Approx(0.40).margin(0.015));
  CHECK(from0 / double(history) == Approx(0.5).margin(0.03));
}

TEST_CASE("Startup evaluation re-checks mastered stages after a restore", "[train][curriculum]") {
  Curriculum c = ThreeStages();
  c.Restore({0, 1}, {2});
  Script script;
  script.results[0] = {0.9, 0.0};
  script.results[1] = {0.1, 0.0};
  const auto e = c.StartupEvaluation(script.Fn());
  CHECK(e.reinstated == std::vector<int>{1});
  CHECK(e.prefill == std::vector<int>{0});
  CHECK(c.queue() == std::vector<int>{1, 2});
  REQUIRE_THROWS_AS(c.Restore({0}, {2}), Error);
}
