// Determinism traces (docs/reliability.md, section 6): with train.trace_params the trainer
// appends a hash of every learner tensor after each update; two fresh trainers with the same
// seed must write the same trace, update by update, at 1 and 2 actor-update threads. And every
// seed and agent must draw from its own RNG stream.
#include <catch2/catch.hpp>

#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "coopnav/core/io.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/rl/masac.hpp"
#include "coopnav/train/trainer.hpp"
#include "rl/tensor_io.hpp"  // libcoopnav/src: UnpackU64 for the RNG states
#include "support/tiny_trainer.hpp"

using namespace coopnav;

namespace {

std::vector<std::string> Lines(const std::string& path) {
  std::vector<std::string> out;
  std::istringstream in(ReadFile(path));
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// The trace of a fresh trainer: header + one "update,hash" row per update.
std::vector<std::string> Trace(const std::string& dir, const std::string& name, std::uint64_t seed, int threads) {
  TrainConfig c = test::TinyConfig(dir);
  c.seed = seed;
  c.rl.threads = threads;
  c.train.trace_params = true;
  Trainer t(c, dir + "/" + name);
  t.Run(3);
  return Lines(dir + "/" + name + "/param_trace.csv");
}

// The first draws of agent i's stream, read back from the learner's checkpoint tensors.
std::uint64_t FirstDraw(const MasacLearner& learner, int agent) {
  const nn::TensorMap t = learner.StateTensors();
  const std::vector<std::uint64_t> w = detail::UnpackU64(t.at("agent" + std::to_string(agent) + ".rng"), 4, "test");
  Rng rng(0);
  rng.set_state({w[0], w[1], w[2], w[3]});
  return rng.NextU64();
}

}  // namespace

TEST_CASE("Two fresh trainers with the same seed write the same parameter trace, update by update",
          "[train][trainer][determinism]") {
  const std::string dir = test::TempDir("trace");
  const std::vector<std::string> a1 = Trace(dir, "a1", 7, 1), b1 = Trace(dir, "b1", 7, 1);
  const std::vector<std::string> a2 = Trace(dir, "a2", 7, 2), b2 = Trace(dir, "b2", 7, 2);
  REQUIRE(a1.size() >= 5);  // header + at least 4 updates
  CHECK(a1[0] == "update,learner_fnv1a");
  CHECK(a1[1].rfind("1,", 0) == 0);
  for (std::size_t k = 1; k < a1.size(); ++k) {
    INFO("row " << k);
    CHECK(b1.at(k) == a1[k]);
    CHECK(a2.at(k) == a1[k]);  // the actor updates do not depend on the thread count
    CHECK(b2.at(k) == a1[k]);
  }
  CHECK(b1.size() == a1.size());
  CHECK(a2.size() == a1.size());
  // The trace can fail: every update changes the hash, and another seed differs from the first update on.
  std::set<std::string> distinct(a1.begin() + 1, a1.end());
  CHECK(distinct.size() == a1.size() - 1);
  const std::vector<std::string> other = Trace(dir, "other", 8, 1);
  REQUIRE(other.size() >= 2);
  CHECK(other[1] != a1[1]);
}

TEST_CASE("A resumed run's parameter trace and episode log equal an uninterrupted run's", "[train][trainer][determinism][resume]") {
  const std::string dir = test::TempDir("trace_resume");
  TrainConfig c = test::TinyConfig(dir);
  c.train.trace_params = true;
  Trainer straight(c, dir + "/straight");
  straight.Run(6);
  {
    Trainer first(c, dir + "/split");
    first.Run(3);  // checkpoint at episode 3
  }
  // What a run killed after that checkpoint leaves: rows past it, and a half-written last row.
  const std::string trace = dir + "/split/param_trace.csv", log = dir + "/split/episodes.csv";
  const std::size_t trace_rows = Lines(trace).size();
  REQUIRE(trace_rows >= 3);
  WriteFileAtomic(trace, ReadFile(trace) + "999,0123456789abcdef\n1000,01234");
  WriteFileAtomic(log, ReadFile(log) + "4,tiny,tiny,p1/fwd,40\n");
  Trainer second(c, dir + "/split");
  second.Resume();
  CHECK(Lines(trace).size() == trace_rows);
  second.Run(6);
  const std::vector<std::string> a = Lines(dir + "/straight/param_trace.csv"), b = Lines(trace);
  REQUIRE(a.size() > trace_rows);
  CHECK(b == a);
  // The episode log matches too, except for the wall-clock column at the end of each row.
  auto without_seconds = [](std::vector<std::string> rows) {
    for (auto& r : rows) r = r.substr(0, r.rfind(','));
    return rows;
  };
  CHECK(without_seconds(Lines(log)) == without_seconds(Lines(dir + "/straight/episodes.csv")));
}

TEST_CASE("Different seeds and different agents draw from distinct RNG streams", "[train][determinism][rng]") {
  MasacConfig cfg;
  cfg.window = 2;
  cfg.hidden = 4;
  cfg.critic_hidden = 4;
  cfg.num_experts = 2;
  std::set<std::uint64_t> first_draws;
  int streams = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    // As the trainer derives the learner's generator from the run seed.
    Rng root(seed);
    Rng learner_rng = root.Fork(1);
    const MasacLearner learner(cfg, 3, learner_rng);
    for (int i = 0; i < 3; ++i, ++streams) first_draws.insert(FirstDraw(learner, i));
    // The trainer's own streams (episode, warm-up, sampling) are forks 2..4 of the same root.
    for (std::uint64_t k = 2; k <= 4; ++k, ++streams) first_draws.insert(root.Fork(k).NextU64());
  }
  CHECK(streams == 48);
  CHECK(first_draws.size() == 48);  // no two streams start alike
  // And the same seed gives the same streams.
  Rng r1(3), r2(3);
  Rng l1 = r1.Fork(1), l2 = r2.Fork(1);
  const MasacLearner x(cfg, 2, l1), y(cfg, 2, l2);
  CHECK(FirstDraw(x, 1) == FirstDraw(y, 1));
}
