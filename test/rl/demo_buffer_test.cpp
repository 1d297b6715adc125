#include "coopnav/rl/demo_buffer.hpp"

#include <catch2/catch.hpp>

#include "coopnav/core/error.hpp"

using coopnav::DemoBuffers;
using coopnav::DemoOutcome;
using coopnav::EpisodeTrajectory;
using coopnav::MasacConfig;
using coopnav::StageInfo;

namespace {

MasacConfig SmallConfig() {
  MasacConfig c;
  c.pair_quota = 30;
  c.scenario_quota = 50;
  c.coop_capacity = 80;
  c.ind_capacity = 25;
  c.tau_gap = 10;
  c.duplicate_gap_fraction = 0.2f;  // gap <= 2 and no collision: stored twice
  c.duplicate_copies = 2;
  c.quality_gap_weight = 1.0f;
  c.quality_length_weight = 0.1f;
  c.quality_collision_weight = 50.0f;
  c.bc_batch_size = 6;
  return c;
}

// Two agents; observation entries hold tag + t so samples are traceable.
EpisodeTrajectory Traj(int len, std::vector<int> arrivals, int collisions, int scenario, int pair, float tag = 0.0f) {
  EpisodeTrajectory tr;
  tr.observations.resize(len, 66);
  tr.actions.resize(len, 6);
  for (int t = 0; t < len; ++t) {
    tr.observations.row(t).head(33).setConstant(tag + static_cast<float>(t));
    tr.observations.row(t).tail(33).setConstant(1000.0f + tag + static_cast<float>(t));
    tr.actions.row(t).setConstant(0.01f * static_cast<float>(t));
  }
  tr.arrival_step = std::move(arrivals);
  tr.collisions = collisions;
  tr.scenario_id = scenario;
  tr.pair_id = pair;
  return tr;
}

std::vector<double> Scores(const coopnav::CoopDemoBuffer& b) {
  std::vector<double> s;
  for (const auto& e : b.entries()) s.push_back(e.score);
  return s;
}

}  // namespace

TEST_CASE("OnEpisodeEnd routes episodes by the paper's rules", "[rl][demo]") {
  DemoBuffers d(SmallConfig(), 2, 4);
  const StageInfo stage{2, 1};
  CHECK(d.OnEpisodeEnd(Traj(10, {9, -1}, 0, 2, 1), stage) == DemoOutcome::kIndividualStored);
  CHECK(d.individual(0).occupancy() == 10);  // steps 0..arrival
  CHECK(d.OnEpisodeEnd(Traj(10, {-1, 4}, 0, 2, 1), stage) == DemoOutcome::kIndividualStored);
  CHECK(d.individual(1).occupancy() == 5);
  CHECK(d.individual(1).trajectory_observations(0)(4, 0) == Approx(1004.0f));  // agent 1's own columns
  CHECK(d.OnEpisodeEnd(Traj(10, {-1, 4}, 0, 2, 0), stage) == DemoOutcome::kIndividualOffStage);
  CHECK(d.OnEpisodeEnd(Traj(10, {-1, 4}, 0, 3, 1), stage) == DemoOutcome::kIndividualOffStage);
  CHECK(d.OnEpisodeEnd(Traj(10, {-1, -1}, 0, 2, 1), stage) == DemoOutcome::kNoArrival);
  CHECK(d.OnEpisodeEnd(Traj(12, {0, 11}, 0, 5, 0), stage) == DemoOutcome::kCoopGapTooLarge);
  CHECK(d.OnEpisodeEnd(Traj(12, {1, 11}, 0, 5, 0), stage) == DemoOutcome::kCoopStored);  // gap 10 = tau_gap
  CHECK(d.coop().occupancy() == 12);
  CHECK(d.individual(1).occupancy() == 5);  // coop episodes do not feed the individual buffers

  MasacConfig off = SmallConfig();
  off.demo_buffers = false;
  DemoBuffers none(off, 2, 4);
  CHECK(none.OnEpisodeEnd(Traj(12, {1, 11}, 0, 5, 0), stage) == DemoOutcome::kDisabled);
  CHECK_THROWS_AS(d.OnEpisodeEnd(Traj(12, {1}, 0, 5, 0), stage), coopnav::Error);
}

TEST_CASE("The best coop trajectories are stored more than once", "[rl][demo]") {
  coopnav::CoopDemoBuffer b(SmallConfig(), 2);
  REQUIRE(b.Add(Traj(5, {3, 4}, 0, 0, 0)));  // gap 1, clean: 2 copies
  CHECK(b.entries().back().copies == 2);
  REQUIRE(b.Add(Traj(5, {1, 4}, 0, 0, 1)));  // gap 3: 1 copy
  CHECK(b.entries().back().copies == 1);
  REQUIRE(b.Add(Traj(5, {4, 4}, 1, 0, 2)));  // collision: 1 copy
  CHECK(b.entries().back().copies == 1);
  CHECK(b.occupancy() == 20);
  CHECK(b.PairOccupancy(0, 0) == 10);
  // Sampling weight follows the copies: pair 0 holds half the transitions.
  coopnav::Rng rng(3);
  std::vector<std::pair<int, int>> steps;
  b.SampleSteps(4000, rng, &steps);
  int first = 0;
  for (const auto& s : steps) first += s.first == 0;
  CHECK(std::abs(first - 2000) < 150);
}

TEST_CASE("A full pair quota replaces its lowest-scored trajectory and refuses worse ones", "[rl][demo]") {
  coopnav::CoopDemoBuffer b(SmallConfig(), 2);
  REQUIRE(b.Add(Traj(10, {1, 9}, 0, 0, 0)));  // gap 8, score -9
  REQUIRE(b.Add(Traj(10, {3, 9}, 0, 0, 0)));  // gap 6, score -7
  REQUIRE(b.Add(Traj(10, {5, 9}, 0, 0, 0)));  // gap 4, score -5
  CHECK(b.PairOccupancy(0, 0) == 30);
  REQUIRE(b.Add(Traj(10, {4, 9}, 0, 0, 0)));  // gap 5, score -6: evicts -9
  CHECK(Scores(b) == std::vector<double>{-7, -5, -6});
  CHECK_FALSE(b.Add(Traj(10, {0, 9}, 0, 0, 0)));  // gap 9, score -10: refused, nothing changes
  CHECK(Scores(b) == std::vector<double>{-7, -5, -6});
  CHECK_FALSE(b.Add(Traj(20, {17, 19}, 0, 0, 0)));  // gap 2, 2 copies = 40 > pair quota 30: too long
  CHECK(Scores(b).size() == 3);
}

TEST_CASE("Ties in the quota evict the oldest trajectory first", "[rl][demo]") {
  coopnav::CoopDemoBuffer b(SmallConfig(), 2);
  REQUIRE(b.Add(Traj(10, {3, 9}, 0, 0, 0, 100.0f)));
  REQUIRE(b.Add(Traj(10, {3, 9}, 0, 0, 0, 200.0f)));
  REQUIRE(b.Add(Traj(10, {3, 9}, 0, 0, 0, 300.0f)));
  REQUIRE(b.Add(Traj(10, {5, 9}, 0, 0, 0, 400.0f)));
  CHECK(b.entries().front().observations(0, 0) == Approx(200.0f));
}

TEST_CASE("The scenario quota evicts across pairs, the total quota from the largest scenario", "[rl][demo]") {
  coopnav::CoopDemoBuffer b(SmallConfig(), 2);
  REQUIRE(b.Add(Traj(10, {3, 9}, 0, 0, 0)));  // -7
  REQUIRE(b.Add(Traj(10, {5, 9}, 0, 0, 1)));  // -5
  REQUIRE(b.Add(Traj(10, {4, 9}, 0, 0, 2)));  // -6
  REQUIRE(b.Add(Traj(10, {6, 9}, 0, 0, 3)));  // -4
  REQUIRE(b.Add(Traj(10, {6, 9}, 0, 0, 4)));  // -4: scenario 0 at its quota 50
  CHECK(b.ScenarioOccupancy(0) == 50);
  REQUIRE(b.Add(Traj(10, {5, 9}, 0, 0, 5)));  // -5 evicts the scenario's worst (-7, pair 0)
  CHECK(b.PairOccupancy(0, 0) == 0);
  CHECK(b.ScenarioOccupancy(0) == 50);
  CHECK_FALSE(b.Add(Traj(10, {1, 9}, 0, 0, 6)));  // -9 is worse than everything in scenario 0
  // Scenario 1 fills the rest of M_coop = 80, then takes room from scenario 0 (the largest),
  // even with a worse score.
  REQUIRE(b.Add(Traj(10, {5, 9}, 0, 1, 0)));
  REQUIRE(b.Add(Traj(10, {5, 9}, 0, 1, 1)));
  REQUIRE(b.Add(Traj(10, {5, 9}, 0, 1, 2)));
  CHECK(b.occupancy() == 80);
  REQUIRE(b.Add(Traj(10, {0, 9}, 0, 1, 3)));  // score -10
  CHECK(b.occupancy() == 80);
  CHECK(b.ScenarioOccupancy(0) == 40);
  CHECK(b.PairOccupancy(0, 2) == 0);  // scenario 0's worst (-6) went
  CHECK(b.ScenarioOccupancy(1) == 40);
}

TEST_CASE("Individual buffers are first in, first out", "[rl][demo]") {
  coopnav::IndividualDemoBuffer b(25);
  coopnav::RlMatrix o = coopnav::RlMatrix::Zero(10, 33), a = coopnav::RlMatrix::Zero(10, 3);
  for (int k = 0; k < 3; ++k) {
    o.setConstant(static_cast<float>(k));
    REQUIRE(b.Add(o, a));
  }
  CHECK(b.num_trajectories() == 2);
  CHECK(b.occupancy() == 20);
  CHECK(b.trajectory_observations(0)(0, 0) == Approx(1.0f));
  CHECK_FALSE(b.Add(coopnav::RlMatrix::Zero(26, 33), coopnav::RlMatrix::Zero(26, 3)));
}

TEST_CASE("beta_coop grows linearly from beta_min to beta_max with coop occupancy", "[rl][demo]") {
  MasacConfig c = SmallConfig();
  c.coop_capacity = c.scenario_quota = c.pair_quota = 20;
  c.beta_min = 0.03f;
  c.beta_max = 0.4f;
  DemoBuffers d(c, 2, 4);
  CHECK(d.Beta() == Approx(0.03f));
  REQUIRE(d.OnEpisodeEnd(Traj(10, {5, 9}, 0, 0, 0), {}) == DemoOutcome::kCoopStored);
  CHECK(d.Beta() == Approx(0.03f + 0.37f * 0.5f));
  REQUIRE(d.OnEpisodeEnd(Traj(10, {5, 9}, 0, 0, 0), {}) == DemoOutcome::kCoopStored);
  CHECK(d.Beta() == Approx(0.4f));
}

TEST_CASE("SampleBc weights the coop term 1 and the individual term lambda", "[rl][demo]") {
  MasacConfig c = SmallConfig();
  c.bc_lambda = 0.25f;
  DemoBuffers d(c, 2, 4);
  REQUIRE(d.OnEpisodeEnd(Traj(6, {3, 5}, 0, 0, 0, 100.0f), {}) == DemoOutcome::kCoopStored);
  REQUIRE(d.OnEpisodeEnd(Traj(8, {7, -1}, 0, 0, 0, 500.0f), {}) == DemoOutcome::kIndividualStored);
  coopnav::Rng rng(11);
  coopnav::BcBatch bc;
  d.SampleBc(rng, &bc);
  CHECK(bc.beta == Approx(d.Beta()));
  REQUIRE(bc.actions[0].rows() == 12);  // 6 coop + 6 individual
  REQUIRE(bc.actions[1].rows() == 6);   // agent 1 has no individual demos
  CHECK(bc.weights[0].topRows(6).sum() == Approx(1.0f));
  CHECK(bc.weights[0].bottomRows(6).sum() == Approx(0.25f));
  CHECK(bc.weights[1].sum() == Approx(1.0f));
  for (int r = 0; r < 12; ++r) {
    // Window rows end at step t, padded with step 0; the action is the one taken at t.
    const float t = bc.actions[0](r, 0) / 0.01f;
    const float base = r < 6 ? 100.0f : 500.0f;
    for (int k = 0; k < 4; ++k)
      CHECK(bc.windows[0](r * 4 + k, 0) == Approx(base + std::max(0.0f, t - static_cast<float>(3 - k))).margin(1e-3));
  }
  for (int r = 0; r < 6; ++r) CHECK(bc.windows[1](r * 4 + 3, 0) == Approx(1100.0f + bc.actions[1](r, 0) / 0.01f).margin(1e-3));
}

TEST_CASE("Demo buffers round-trip through checkpoint tensors, and refuse a foreign shape", "[rl][demo][checkpoint]") {
  DemoBuffers d(SmallConfig(), 2, 4);
  REQUIRE(d.OnEpisodeEnd(Traj(6, {3, 5}, 0, 0, 0, 100.0f), {}) == DemoOutcome::kCoopStored);  // stored twice
  REQUIRE(d.OnEpisodeEnd(Traj(9, {0, 8}, 1, 1, 2, 200.0f), {}) == DemoOutcome::kCoopStored);
  REQUIRE(d.OnEpisodeEnd(Traj(8, {7, -1}, 0, 0, 0, 500.0f), {}) == DemoOutcome::kIndividualStored);
  coopnav::nn::TensorMap tensors;
  d.SaveTensors("demo.", &tensors);

  DemoBuffers back(SmallConfig(), 2, 4);
  back.LoadTensors(tensors, "demo.", "buffers.safetensors");
  REQUIRE(back.coop().entries().size() == d.coop().entries().size());
  for (std::size_t k = 0; k < d.coop().entries().size(); ++k) {
    const auto& a = d.coop().entries()[k];
    const auto& b = back.coop().entries()[k];
    CHECK(a.observations == b.observations);
    CHECK(a.actions == b.actions);
    CHECK(a.score == b.score);
    CHECK(a.copies == b.copies);
    CHECK(a.scenario_id == b.scenario_id);
    CHECK(a.pair_id == b.pair_id);
  }
  CHECK(back.coop().occupancy() == d.coop().occupancy());
  CHECK(back.coop().PairOccupancy(1, 2) == 9);
  for (int i = 0; i < 2; ++i) {
    REQUIRE(back.individual(i).num_trajectories() == d.individual(i).num_trajectories());
    CHECK(back.individual(i).occupancy() == d.individual(i).occupancy());
  }
  CHECK(back.individual(0).trajectory_observations(0) == d.individual(0).trajectory_observations(0));
  CHECK(back.Beta() == d.Beta());
  // The same draws from the restored buffers: what resume equivalence needs.
  coopnav::Rng r1(5), r2(5);
  coopnav::BcBatch b1, b2;
  d.SampleBc(r1, &b1);
  back.SampleBc(r2, &b2);
  CHECK(b1.windows[0] == b2.windows[0]);
  CHECK(b1.actions[1] == b2.actions[1]);

  // Three agents cannot load a two-agent checkpoint: the error names the source.
  DemoBuffers other(SmallConfig(), 3, 4);
  CHECK_THROWS_WITH(other.LoadTensors(tensors, "demo.", "buffers.safetensors"), Catch::Contains("buffers.safetensors"));
}
