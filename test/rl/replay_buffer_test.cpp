#include "coopnav/rl/replay_buffer.hpp"

#include <catch2/catch.hpp>

#include "coopnav/core/error.hpp"

using coopnav::ReplayBatch;
using coopnav::ReplayBuffer;
using coopnav::RlMatrix;
using coopnav::TeamStep;

namespace {

// Observation of agent i at global step g: every entry encodes (g, i) so windows are readable.
RlMatrix Obs(int n, int d, float g) {
  RlMatrix o(n, d);
  for (int i = 0; i < n; ++i) o.row(i).setConstant(g + 1000.0f * static_cast<float>(i));
  return o;
}

// Adds episodes of the given lengths; global step counter g, observation value = g, next = g+0.5.
void AddEpisodes(ReplayBuffer* rb, const std::vector<int>& lengths, float* g) {
  const int n = rb->num_agents(), d = rb->obs_dim();
  for (int len : lengths) {
    for (int t = 0; t < len; ++t) {
      RlMatrix o = Obs(n, d, *g), no = Obs(n, d, *g + 0.5f);
      RlMatrix a = RlMatrix::Constant(n, rb->action_dim(), 0.01f * *g);
      TeamStep s;
      s.obs = &o;
      s.next_obs = &no;
      s.action = &a;
      s.reward = *g;
      s.done = (t == len - 1);
      s.episode_start = (t == 0);
      s.scenario_id = 3;
      s.pair_id = static_cast<int>(*g) % 2;
      rb->Add(s);
      *g += 1.0f;
    }
  }
}

}  // namespace

TEST_CASE("ReplayBuffer windows are padded with the episode's first observation", "[rl][replay]") {
  ReplayBuffer rb(100, 2, 4, 5, 3);
  float g = 0.0f;
  AddEpisodes(&rb, {3, 6}, &g);  // episode A: steps 0..2, episode B: steps 3..8
  ReplayBatch batch;
  rb.Gather({0, 1, 4, 8}, &batch);
  // position 0 (first step of A): window = [0,0,0,0], next window = [0,0,0,0.5]
  const auto& w0 = batch.windows[0];
  const auto& nw0 = batch.next_windows[0];
  const std::vector<float> expect_w[4] = {{0, 0, 0, 0}, {0, 0, 0, 1}, {3, 3, 3, 4}, {5, 6, 7, 8}};
  const std::vector<float> expect_nw[4] = {{0, 0, 0, 0.5f}, {0, 0, 1, 1.5f}, {3, 3, 4, 4.5f}, {6, 7, 8, 8.5f}};
  for (int b = 0; b < 4; ++b)
    for (int k = 0; k < 4; ++k) {
      CHECK(w0(b * 4 + k, 0) == Approx(expect_w[b][static_cast<std::size_t>(k)]));
      CHECK(nw0(b * 4 + k, 0) == Approx(expect_nw[b][static_cast<std::size_t>(k)]));
      // agent 1 reads its own columns
      CHECK(batch.windows[1](b * 4 + k, 2) == Approx(1000.0f + expect_w[b][static_cast<std::size_t>(k)]));
    }
  CHECK(batch.reward(2, 0) == Approx(4.0f));
  CHECK(batch.done(0, 0) == 0.0f);
  CHECK(batch.done(3, 0) == 1.0f);
  CHECK(batch.state(3, 0) == Approx(8.0f));
  CHECK(batch.state(3, 5) == Approx(1008.0f));
  CHECK(batch.next_state(3, 5) == Approx(1008.5f));
  CHECK(batch.actions(3, 4) == Approx(0.08f));
  CHECK(batch.scenario_id[1] == 3);
  CHECK(batch.pair_id[1] == 1);
}

TEST_CASE("ReplayBuffer windows stay inside the episode across the ring wrap", "[rl][replay]") {
  ReplayBuffer rb(7, 1, 4, 2, 3);
  float g = 0.0f;
  AddEpisodes(&rb, {5, 5}, &g);  // steps 0..9; ring keeps steps 3..9 (slots wrap)
  REQUIRE(rb.size() == 7);
  ReplayBatch batch;
  // logical 0 = step 3 (episode A, in-episode step 3, but steps 0..2 are gone: pad with oldest stored)
  // logical 2 = step 5 (first of episode B), logical 4 = step 7, logical 6 = step 9 (in slot 2)
  rb.Gather({0, 1, 2, 4, 6}, &batch);
  const std::vector<float> expect[5] = {{3, 3, 3, 3}, {3, 3, 3, 4}, {5, 5, 5, 5}, {5, 5, 6, 7}, {6, 7, 8, 9}};
  const std::vector<float> expect_next[5] = {
      {3, 3, 3, 3.5f}, {3, 3, 4, 4.5f}, {5, 5, 5, 5.5f}, {5, 6, 7, 7.5f}, {7, 8, 9, 9.5f}};
  for (int b = 0; b < 5; ++b)
    for (int k = 0; k < 4; ++k) {
      CHECK(batch.windows[0](b * 4 + k, 1) == Approx(expect[b][static_cast<std::size_t>(k)]));
      CHECK(batch.next_windows[0](b * 4 + k, 1) == Approx(expect_next[b][static_cast<std::size_t>(k)]));
    }
}

TEST_CASE("ReplayBuffer samples uniformly and reproducibly with an explicit Rng", "[rl][replay]") {
  ReplayBuffer rb(50, 1, 2, 1, 3);
  float g = 0.0f;
  AddEpisodes(&rb, {10, 10}, &g);
  coopnav::Rng r1(7), r2(7);
  ReplayBatch b1, b2;
  rb.Sample(64, r1, &b1);
  rb.Sample(64, r2, &b2);
  CHECK(b1.state == b2.state);
  std::vector<int> counts(20, 0);
  coopnav::Rng r3(1);
  for (int rep = 0; rep < 200; ++rep) {
    rb.Sample(100, r3, &b1);
    for (int b = 0; b < 100; ++b) counts[static_cast<std::size_t>(b1.state(b, 0))]++;
  }
  for (int c : counts) CHECK(std::abs(c - 1000) < 150);  // 20000 draws over 20 steps
}

TEST_CASE("ReplayBuffer rejects wrong shapes", "[rl][replay]") {
  ReplayBuffer rb(5, 2, 2, 3, 3);
  RlMatrix o(1, 3), a(2, 3);
  TeamStep s;
  s.obs = &o;
  s.next_obs = &o;
  s.action = &a;
  CHECK_THROWS_AS(rb.Add(s), coopnav::Error);
  ReplayBatch batch;
  coopnav::Rng rng(0);
  CHECK_THROWS_AS(rb.Sample(4, rng, &batch), coopnav::Error);
}
