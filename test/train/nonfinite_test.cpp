// The trainer's side of the non-finite guard (docs/reliability.md, section 5): every refused
// update is logged as a nonfinite_update event naming what was non-finite, training stops after
// train.max_nonfinite_updates in a row with a clear error, and the newest checkpoint stays the
// last finite one.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/nn/safetensors.hpp"
#include "coopnav/rl/masac.hpp"
#include "coopnav/train/trainer.hpp"
#include "support/tiny_trainer.hpp"

using namespace coopnav;

namespace {
int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

std::string Trimmed(std::string s) {
  while (!s.empty() && s.back() == '\n') s.pop_back();
  return s;
}
}  // namespace

TEST_CASE("Training stops after max_nonfinite_updates refused updates and LATEST stays the last finite checkpoint",
          "[train][trainer][nonfinite]") {
  const std::string dir = test::TempDir("nonfinite_stop");
  TrainConfig c = test::TinyConfig(dir);
  c.train.max_nonfinite_updates = 3;
  Trainer t(c, dir + "/run");
  t.Run(3);  // finite training; Run ends with a checkpoint
  const std::string latest = Trimmed(ReadFile(dir + "/run/LATEST"));
  const long updates_before = t.counters().updates;
  REQUIRE(updates_before > 0);
  const nn::TensorMap before = t.learner().StateTensors();

  // From now on every critic gradient holds a NaN, so every update is refused.
  t.learner().set_gradient_hook([](const std::string& step, const std::vector<nn::NamedParameter>& params) {
    if (step == "critic") params.front().parameter->grad(0, 0) = NAN;
  });
  REQUIRE_THROWS_WITH(t.Run(20), Catch::Contains("training stopped: 3 non-finite updates in a row (train.max_nonfinite_updates)") &&
                                     Catch::Contains("last: critic gradient of") &&
                                     Catch::Contains("the newest checkpoint (LATEST) is the last finite one"));
  CHECK(t.counters().updates == updates_before + 3);
  const std::string events = ReadFile(dir + "/run/events.jsonl");
  CHECK(Count(events, "\"event\":\"nonfinite_update\"") == 3);
  CHECK(Count(events, "\"skipped\":true") == 3);
  CHECK(events.find("\"in_a_row\":3") != std::string::npos);
  // No checkpoint was written during the failing run, and the networks never moved.
  CHECK(Trimmed(ReadFile(dir + "/run/LATEST")) == latest);
  const nn::TensorMap after = t.learner().StateTensors();
  for (const auto& [name, tensor] : before) {
    if (name.find("rng") != std::string::npos) continue;
    INFO(name);
    CHECK(after.at(name).data == tensor.data);
  }
  // The checkpoint LATEST names is finite and resumes.
  const nn::TensorMap saved =
      nn::DecodeSafetensors(ReadFile(dir + "/run/" + latest + "/learner.safetensors", std::size_t{1} << 30), "ckpt").tensors;
  for (const auto& [name, tensor] : saved)
    for (float v : tensor.data) REQUIRE(std::isfinite(v));
  Trainer resumed(c, dir + "/run");
  resumed.Resume();
  CHECK(resumed.counters().episode == 3);
}

TEST_CASE("A finite update resets the non-finite count", "[train][trainer][nonfinite]") {
  const std::string dir = test::TempDir("nonfinite_reset");
  TrainConfig c = test::TinyConfig(dir);
  c.train.max_nonfinite_updates = 2;
  Trainer t(c, dir + "/run");
  // Every other update is refused: never two in a row, so training completes.
  int calls = 0;
  t.learner().set_gradient_hook([&calls](const std::string& step, const std::vector<nn::NamedParameter>& params) {
    if (step == "critic" && calls++ % 2 == 0) params.front().parameter->grad(0, 0) = INFINITY;
  });
  const TrainRunSummary s = t.Run(4);
  CHECK(s.episodes == 4);
  const std::string events = ReadFile(dir + "/run/events.jsonl");
  CHECK(Count(events, "\"event\":\"nonfinite_update\"") == (s.updates + 1) / 2);
  CHECK(events.find("\"in_a_row\":2") == std::string::npos);
}
