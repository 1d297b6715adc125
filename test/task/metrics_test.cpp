#include <catch2/catch.hpp>

#include <array>
#include <string>

#include "coopnav/core/error.hpp"
#include "coopnav/task/metrics.hpp"

using namespace coopnav;

namespace {
EpisodeRecord Episode(std::vector<char> arrived, std::vector<int> arrival, std::vector<double> dist, std::vector<int> collisions,
                      int steps = 100) {
  EpisodeRecord e;
  e.steps = steps;
  e.arrived = arrived;
  e.arrival_step = arrival;
  e.terminal_distance = dist;
  e.collisions = collisions;
  e.path_length = {20.0, 25.0};
  e.shortest_path = {10.0, 10.0};
  e.intervention_steps = {10, 0};
  return e;
}
}  // namespace

TEST_CASE("The intervention rate is flagged agent-steps over steps x agents", "[task][metrics]") {
  // 2 agents, 30 steps, 15 overridden agent-steps (an arrived agent's hovering steps count).
  CHECK(coopnav::AgentStepRate(15, 2 * 30) == 0.25);
  CHECK(coopnav::AgentStepRate(0, 0) == 0.0);
  CHECK(coopnav::AgentStepRate(7, 7) == 1.0);
}

TEST_CASE("Wilson interval matches hand-computed values", "[task][metrics]") {
  // 16 of 20: p = 0.8, z = 1.96: centre = (0.8 + 0.09604) / 1.19208 = 0.75167,
  // half = 1.96 sqrt(0.008 + 0.0024010) / 1.19208 = 0.16771 -> [0.5840, 0.9193].
  const Interval w = WilsonInterval(16, 20);
  CHECK(w.lo == Approx(0.5840).margin(2e-4));
  CHECK(w.hi == Approx(0.9193).margin(2e-4));
  const Interval zero = WilsonInterval(0, 20);  // [0, 0.1611]
  CHECK(zero.lo == 0.0);
  CHECK(zero.hi == Approx(0.1611).margin(2e-4));
}

TEST_CASE("Bootstrap interval brackets the mean and is reproducible", "[task][metrics]") {
  const std::vector<double> v = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  const Interval a = BootstrapMeanInterval(v), b = BootstrapMeanInterval(v);
  CHECK(a.lo == b.lo);
  CHECK(a.lo < 5.5);
  CHECK(a.hi > 5.5);
  // Standard error of the mean = 2.87 / sqrt(10) = 0.908: the 95% interval is about +-1.8.
  CHECK(a.hi - a.lo == Approx(3.5).margin(0.6));
  const Interval c = BootstrapMeanInterval({3.0, 3.0, 3.0});
  CHECK(c.lo == 3.0);
  CHECK(c.hi == 3.0);
}

TEST_CASE("Bootstrap interval of a ratio of sums resamples numerator and denominator together", "[task][metrics]") {
  // Equal denominators: the ratio of sums is the mean of the per-item ratios, resample by resample.
  const std::vector<double> rates = {0.1, 0.4, 0.0, 0.25, 0.6};
  const Interval mean = BootstrapMeanInterval(rates);
  std::vector<double> num;
  for (double r : rates) num.push_back(r * 300.0);
  const Interval ratio = BootstrapRatioInterval(num, std::vector<double>(rates.size(), 300.0));
  CHECK(ratio.lo == Approx(mean.lo));
  CHECK(ratio.hi == Approx(mean.hi));
  // Every item at 10 / 40 whatever its length: every resample gives exactly 0.25.
  const Interval same = BootstrapRatioInterval({10, 20, 5}, {40, 80, 20});
  CHECK(same.lo == 0.25);
  CHECK(same.hi == 0.25);
  // Long items weigh more. Rates 0.9 (90 / 100), 0, 0 and 0.5 (each x / 10): one pick of the long
  // item already pulls a resample's pooled ratio to >= 90 / 130 = 0.69, while the mean of the four
  // rates is at most 0.9 and typically near 0.35; so the upper end of the ratio-of-sums interval
  // lies well above the mean-of-rates one.
  const Interval pooled = BootstrapRatioInterval({90, 0, 0, 5}, {100, 10, 10, 10});
  const Interval of_rates = BootstrapMeanInterval({0.9, 0.0, 0.0, 0.5});
  CHECK(pooled.hi > 0.8);
  CHECK(pooled.hi <= 0.9);
  CHECK(of_rates.hi < 0.8);
  CHECK(pooled.hi > of_rates.hi + 0.1);
  CHECK(BootstrapRatioInterval({}, {}).hi == 0.0);
  CHECK_THROWS_WITH(BootstrapRatioInterval({1, 2}, {1}), Catch::Contains("2 numerators but 1 denominators"));
}

TEST_CASE("Summarize computes eta, xi, distance, gap, SPL and rates on scripted episodes", "[task][metrics]") {
  std::vector<EpisodeRecord> episodes = {
      Episode({1, 1}, {40, 50}, {1.0, 1.5}, {0, 0}),   // success, gap 10
      Episode({1, 1}, {60, 90}, {1.2, 1.8}, {1, 0}),   // success with a collision, gap 30
      Episode({1, 0}, {45, -1}, {1.0, 8.0}, {0, 0}),   // partial
      Episode({0, 0}, {-1, -1}, {6.0, 9.5}, {0, 3}),   // failure with collisions
  };
  const MetricSummary s = Summarize(episodes);
  CHECK(s.episodes == 4);
  CHECK(s.eta == 0.5);
  CHECK(s.xi == 0.5);
  CHECK(s.all_arrived_episodes == 2);
  CHECK(s.collision_episodes == 2);
  CHECK(s.terminal_distance == Approx((1.0 + 1.5 + 1.2 + 1.8 + 1.0 + 8.0 + 6.0 + 9.5) / 8));
  CHECK(s.arrival_gap == Approx(20.0));
  CHECK(s.arrival_gap_episodes == 2);
  // SPL: agent 0 arrives 3 times (10 / 20 each), agent 1 twice (10 / 25 each), over 8 agent-episodes.
  CHECK(s.spl == Approx((3 * 0.5 + 2 * 0.4) / 8));
  CHECK(s.per_agent_success == std::vector<double>{0.75, 0.5});
  CHECK(s.intervention_rate == Approx(40.0 / 800.0));
  CHECK(s.episode_length == 100);
  // Intervals: Wilson for eta, xi and each agent's success; bootstrap over episodes for the means
  // (every episode has the same length and intervention rate here, so those intervals are points).
  CHECK(s.eta_ci.lo == WilsonInterval(2, 4).lo);
  CHECK(s.xi_ci.hi == WilsonInterval(2, 4).hi);
  REQUIRE(s.per_agent_success_ci.size() == 2);
  CHECK(s.per_agent_success_ci[0].lo == WilsonInterval(3, 4).lo);
  CHECK(s.per_agent_success_ci[1].hi == WilsonInterval(2, 4).hi);
  CHECK(s.episode_length_ci.lo == 100.0);
  CHECK(s.episode_length_ci.hi == 100.0);
  CHECK(s.intervention_rate_ci.lo == Approx(0.05));
  CHECK(s.intervention_rate_ci.hi == Approx(0.05));
  CHECK(s.terminal_distance_ci.lo < s.terminal_distance);
  CHECK(s.terminal_distance_ci.hi > s.terminal_distance);
  CHECK(s.arrival_gap_ci.lo == 10.0);  // the two all-arrived episodes have gaps 10 and 30
  CHECK(s.arrival_gap_ci.hi == 30.0);
}

TEST_CASE("Mean gate weights are per step, over the episodes that have a gate", "[task][metrics]") {
  std::vector<EpisodeRecord> episodes = {Episode({1, 1}, {40, 50}, {1, 1}, {0, 0}, 100),
                                         Episode({1, 1}, {40, 50}, {1, 1}, {0, 0}, 300)};
  episodes[0].gate_weight_sum = {{60, 40}, {10, 90}};    // 100 steps
  episodes[1].gate_weight_sum = {{240, 60}, {150, 150}};  // 300 steps
  const MetricSummary s = Summarize(episodes);
  REQUIRE(s.mean_gate_weights.size() == 2);
  CHECK(s.mean_gate_weights[0][0] == Approx(300.0 / 400.0));
  CHECK(s.mean_gate_weights[0][1] == Approx(100.0 / 400.0));
  CHECK(s.mean_gate_weights[1][0] == Approx(160.0 / 400.0));
  CHECK(s.mean_gate_weights[1][1] == Approx(240.0 / 400.0));
  episodes[0].gate_weight_sum.clear();
  episodes[1].gate_weight_sum.clear();
  CHECK(Summarize(episodes).mean_gate_weights.empty());
}

TEST_CASE("Collision types count episodes, and overridden events are a share of all events", "[task][metrics]") {
  std::vector<EpisodeRecord> episodes = {
      Episode({1, 1}, {40, 50}, {1.0, 1.5}, {2, 0}),  // 2 events: static + agent
      Episode({1, 1}, {60, 90}, {1.2, 1.8}, {0, 2}),  // 2 static events, 1 of them overridden
      Episode({1, 1}, {45, 55}, {1.0, 1.0}, {0, 0}),
      Episode({0, 0}, {-1, -1}, {6.0, 9.5}, {0, 0}),
  };
  episodes[0].collisions_by_type = {1, 1, 0};
  episodes[1].collisions_by_type = {2, 0, 0};
  episodes[1].overridden_collisions = 1;
  const MetricSummary s = Summarize(episodes);
  CHECK(s.xi_by_type[0] == 0.5);   // 2 of 4 episodes with a static contact
  CHECK(s.xi_by_type[1] == 0.25);  // 1 of 4 with an agent contact
  CHECK(s.xi_by_type[2] == 0.0);
  CHECK(s.overridden_collision_share == 0.25);  // 1 of 4 events
}

TEST_CASE("SCT is S T_ref / max(T, T_ref) per agent-episode, averaged as SPL", "[task][metrics]") {
  // T_ref in steps (EpisodeRecorder: shortest_path / (v_max_xy dt); 10 m at 2 m/s and 0.1 s = 50).
  std::vector<EpisodeRecord> episodes = {
      Episode({1, 1}, {80, 40}, {1.0, 1.0}, {0, 0}),    // slower than T_ref: 50 / 80; faster: 1
      Episode({1, 0}, {50, -1}, {1.0, 7.0}, {0, 0}),    // exactly T_ref: 1; not arrived: 0
      Episode({1, 1}, {100, 120}, {1.0, 1.0}, {0, 0}),  // agent 1 without a reference: 0
  };
  episodes[0].reference_steps = {50.0, 50.0};
  episodes[1].reference_steps = {50.0, 50.0};
  episodes[2].reference_steps = {25.0, 0.0};
  CHECK(episodes[0].Sct(0) == Approx(0.625));
  CHECK(episodes[0].Sct(1) == 1.0);
  CHECK(episodes[1].Sct(0) == 1.0);
  CHECK(episodes[1].Sct(1) == 0.0);
  CHECK(episodes[2].Sct(0) == Approx(0.25));
  CHECK(episodes[2].Sct(1) == 0.0);
  const MetricSummary s = Summarize(episodes);
  CHECK(s.sct == Approx((0.625 + 1.0 + 1.0 + 0.0 + 0.25 + 0.0) / 6));
  CHECK(s.sct_ci.lo <= s.sct);
  CHECK(s.sct_ci.hi >= s.sct);
  // A record without references (empty) has SCT 0, as SPL without shortest paths.
  EpisodeRecord none = Episode({1, 1}, {40, 50}, {1.0, 1.0}, {0, 0});
  CHECK(none.Sct(0) == 0.0);
  // Makespan: the last arrival of each all-arrived episode (80 and 120), mean 100.
  CHECK(episodes[0].Makespan() == 80);
  CHECK(s.makespan == Approx(100.0));
  CHECK(s.makespan_ci.lo == 80.0);
  CHECK(s.makespan_ci.hi == 120.0);
}

TEST_CASE("The outcome split gives each episode one outcome: arrived, first collision type, deadlock, timeout",
          "[task][metrics]") {
  std::vector<EpisodeRecord> episodes = {
      Episode({1, 1}, {40, 50}, {1.0, 1.0}, {1, 0}),   // arrived, despite a collision
      Episode({1, 0}, {40, -1}, {1.0, 5.0}, {0, 2}),   // first event an agent contact, then a static one
      Episode({0, 0}, {-1, -1}, {5.0, 5.0}, {0, 2}),   // dynamic; no first type recorded (built by hand)
      Episode({0, 1}, {-1, 60}, {4.0, 1.0}, {0, 0}),   // deadlocked at step 120, no collision
      Episode({0, 0}, {-1, -1}, {3.0, 6.0}, {0, 0}),   // nothing: the horizon ran out
      Episode({0, 0}, {-1, -1}, {3.0, 6.0}, {1, 0}),   // deadlocked and a static contact: the contact
  };
  episodes[0].collisions_by_type = {1, 0, 0};
  episodes[0].first_collision_type = 0;
  episodes[1].collisions_by_type = {1, 1, 0};
  episodes[1].first_collision_type = 1;
  episodes[2].collisions_by_type = {0, 0, 2};
  episodes[3].deadlock_step = 120;
  episodes[5].collisions_by_type = {1, 0, 0};
  episodes[5].first_collision_type = 0;
  episodes[5].deadlock_step = 70;
  CHECK(episodes[0].Outcome() == EpisodeOutcome::kArrived);
  CHECK(episodes[1].Outcome() == EpisodeOutcome::kAgentCollision);
  CHECK(episodes[2].Outcome() == EpisodeOutcome::kDynamicCollision);
  CHECK(episodes[3].Outcome() == EpisodeOutcome::kDeadlock);
  CHECK(episodes[4].Outcome() == EpisodeOutcome::kTimeout);
  CHECK(episodes[5].Outcome() == EpisodeOutcome::kStaticCollision);
  const MetricSummary s = Summarize(episodes);
  CHECK(s.outcome_episodes == std::array<int, kNumOutcomes>{1, 1, 1, 1, 1, 1});
  for (int k = 0; k < kNumOutcomes; ++k) {
    CHECK(s.outcome_rate[k] == Approx(1.0 / 6));
    CHECK(s.outcome_ci[k].lo == WilsonInterval(1, 6).lo);
    CHECK(s.outcome_ci[k].hi == WilsonInterval(1, 6).hi);
  }
  CHECK(s.outcome_rate[0] == s.eta);
  // Deadlocks flagged, whatever the outcome: episodes 3 and 5.
  CHECK(s.deadlock_episodes == 2);
  CHECK(s.deadlock_rate == Approx(2.0 / 6));
  CHECK(s.deadlock_ci.lo == WilsonInterval(2, 6).lo);
  CHECK(std::string(OutcomeName(EpisodeOutcome::kDeadlock)) == "deadlock");
  CHECK(std::string(OutcomeName(EpisodeOutcome::kAgentCollision)) == "agent");
}

TEST_CASE("Who flew the agent-steps: shares of steps x agents that sum to 1", "[task][metrics]") {
  // 100 steps x 2 agents each. Episode 1: policy 150, filter 20, override 10, at goal 20.
  // Episode 2: policy 100, filter 0, override 50, at goal 50.
  std::vector<EpisodeRecord> episodes = {Episode({1, 1}, {40, 50}, {1, 1}, {0, 0}),
                                         Episode({1, 1}, {40, 50}, {1, 1}, {0, 0})};
  episodes[0].flown_steps = {150, 20, 10, 20};
  episodes[0].intervention_steps = {10, 0};
  episodes[1].flown_steps = {100, 0, 50, 50};
  episodes[1].intervention_steps = {30, 20};
  const MetricSummary s = Summarize(episodes);
  CHECK(s.flown_share[static_cast<int>(Flown::kPolicy)] == Approx(250.0 / 400));
  CHECK(s.flown_share[static_cast<int>(Flown::kFilter)] == Approx(20.0 / 400));
  CHECK(s.flown_share[static_cast<int>(Flown::kOverride)] == Approx(60.0 / 400));
  CHECK(s.flown_share[static_cast<int>(Flown::kAtGoal)] == Approx(70.0 / 400));
  CHECK(s.flown_share[static_cast<int>(Flown::kOverride)] == Approx(s.intervention_rate));
  // Bootstrap over episodes of a ratio of sums: between the two episodes' own shares.
  CHECK(s.flown_share_ci[static_cast<int>(Flown::kPolicy)].lo == Approx(0.5));
  CHECK(s.flown_share_ci[static_cast<int>(Flown::kPolicy)].hi == Approx(0.75));
  CHECK(std::string(FlownName(Flown::kAtGoal)) == "at_goal");
}

TEST_CASE("DeadlockMonitor flags the first step at which no agent still flying made the progress in the window",
          "[task][metrics]") {
  DeadlockConfig config;
  CHECK(config.progress == 0.5);
  CHECK(config.window == 50);
  config.window = 3;
  DeadlockMonitor m(config);
  m.Reset({10.0, 10.0});
  // Agent 0 gains 1.3 m over steps 0..3; then 9.0 -> 8.6 over steps 1..4 (0.4 m < 0.5); agent 1 none.
  const std::vector<std::vector<double>> d = {{9.0, 10.0}, {8.8, 10.0}, {8.7, 10.0}, {8.6, 10.0}, {8.5, 10.0}};
  const std::vector<char> flying = {0, 0};
  for (int t = 1; t <= 3; ++t) {
    m.Step(d[t - 1], flying);
    CHECK(m.first_step() == -1);
  }
  m.Step(d[3], flying);
  CHECK(m.first_step() == 4);
  m.Step(d[4], flying);
  CHECK(m.first_step() == 4);  // the first step stays
  // One agent's progress is enough: agent 1 moves 0.6 m in every window while agent 0 hovers.
  m.Reset({10.0, 10.0});
  for (int t = 1; t <= 10; ++t) m.Step({10.0, 10.0 - 0.2 * t}, flying);
  CHECK(m.first_step() == -1);
  // An arrived agent does not count: agent 1 arrived at step 1 and hovers, agent 0 stalls.
  m.Reset({10.0, 2.5});
  m.Step({10.0, 1.9}, {0, 1});
  m.Step({10.0, 1.9}, {0, 1});
  CHECK(m.first_step() == -1);  // step 2 < window
  m.Step({10.0, 1.9}, {0, 1});
  CHECK(m.first_step() == 3);
  // Every agent arrived: no deadlock, however still.
  m.Reset({2.5, 2.5});
  for (int t = 1; t <= 10; ++t) m.Step({1.0, 1.0}, {1, 1});
  CHECK(m.first_step() == -1);
  // Moving away counts as negative progress.
  m.Reset({10.0});
  for (int t = 1; t <= 3; ++t) m.Step({10.0 + t}, {0});
  CHECK(m.first_step() == 3);
  config.window = 0;
  CHECK_THROWS_AS(DeadlockMonitor(config), Error);
}
