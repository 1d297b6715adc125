#include <catch2/catch.hpp>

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
