// MappoTrainer checkpoints and --resume (train/mappo_trainer.hpp, docs/mappo.md "Resume"): a run
// of 2n episodes equals n + resume + n (episode log, final weights, counters), with and without
// value normalisation and through TrainFromConfig (the coopnav-train path); a killed run's extra
// log rows are dropped; a corrupt or mismatched checkpoint is refused naming the file.
#include <catch2/catch.hpp>

#include <atomic>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/train/mappo_trainer.hpp"
#include "coopnav/train/run.hpp"
#include "coopnav/train/trainer.hpp"
#include "support/tiny_trainer.hpp"

using namespace coopnav;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

// The tiny arena of the MASAC trainer tests (40-step episodes), tiny networks, an update every
// 2 episodes (so a checkpoint after an odd episode holds a half-filled rollout), evaluations and a
// zero-shot final evaluation (both advance the acting stream).
MappoTrainConfig TinyMappo(const std::string& dir, bool value_norm, bool recurrent = false) {
  const TrainConfig masac = test::TinyConfig(dir);  // writes dir/tiny_arena.json
  MappoTrainConfig c;
  c.seed = 11;
  c.episodes = 6;
  c.scenarios = masac.curriculum.stages;
  c.rl.hidden = 16;
  c.rl.critic_hidden = 16;
  c.rl.rollout_episodes = 2;
  c.rl.epochs = 2;
  c.rl.num_minibatches = 2;
  c.rl.value_norm = value_norm;
  c.rl.recurrent = recurrent;
  c.task.obs.history = 4;
  c.rl.window = 4;
  c.rl.chunk_length = 7;
  c.eval.interval = 2;
  c.eval.episodes = 2;
  c.train.final_eval = c.scenarios;
  c.train.checkpoint_interval = 4;
  return c;
}

std::vector<std::string> Lines(const std::string& path) {
  std::vector<std::string> out;
  std::istringstream in(ReadFile(path));
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// episodes.csv without the wall-clock column at the end of each row.
std::vector<std::string> LogWithoutSeconds(const std::string& path) {
  std::vector<std::string> rows = Lines(path);
  for (auto& r : rows) r = r.substr(0, r.rfind(','));
  return rows;
}

std::string Latest(const std::string& run) {
  std::string name = ReadFile(run + "/LATEST");
  while (!name.empty() && name.back() == '\n') name.pop_back();
  return run + "/" + name;
}

}  // namespace

TEST_CASE("A MAPPO run of 2n episodes equals n, checkpoint, resume, n more", "[train][mappo][resume]") {
  // 0: MLP, 1: MLP + value normalisation, 2: recurrent + value normalisation.
  const int mode = GENERATE(0, 1, 2);
  const bool value_norm = mode >= 1;
  const std::string dir = test::TempDir("mappo_resume_" + std::to_string(mode));
  const MappoTrainConfig c = TinyMappo(dir, value_norm, /*recurrent=*/mode == 2);
  MappoTrainer straight(c, dir + "/straight");
  straight.Run(6);
  {
    MappoTrainer first(c, dir + "/split");
    first.Run(3);  // checkpoints at episode 3 with one of the two episodes of the next rollout
  }
  // What a run killed after that checkpoint leaves: a row and events past it, a half-written row.
  const std::string log = dir + "/split/episodes.csv", events = dir + "/split/events.jsonl";
  WriteFileAtomic(log, ReadFile(log) + "4,tiny,tiny,p1,40,1,0,0,0,0,0,999,9,0,0,0,0,0,0,0,1\n5,tiny,ti");
  WriteFileAtomic(events, ReadFile(events) + R"({"event":"evaluation","episode":4,"eta":1})" "\n" R"({"event":"chec)");
  MappoTrainer second(c, dir + "/split");
  second.Resume();
  CHECK(second.counters().episode == 3);
  CHECK(Lines(log).size() == 4);  // header + episodes 1..3
  second.Run(6);
  CHECK(second.counters().episode == 6);
  CHECK(second.counters().env_steps == straight.counters().env_steps);
  CHECK(second.counters().updates == straight.counters().updates);
  CHECK(second.learner().Hash() == straight.learner().Hash());
  if (value_norm) {
    CHECK(second.learner().value_norm().running_mean() == straight.learner().value_norm().running_mean());
    CHECK(second.learner().value_norm().debiasing_term() > 0.0);
  }
  CHECK(ReadFile(dir + "/split/policy.safetensors") == ReadFile(dir + "/straight/policy.safetensors"));
  CHECK(LogWithoutSeconds(log) == LogWithoutSeconds(dir + "/straight/episodes.csv"));
  const std::string ev = ReadFile(events);
  CHECK(ev.find("\"episode\":4,\"eta\":1") == std::string::npos);
  CHECK(ev.find("{\"event\":\"chec{") == std::string::npos);
  CHECK_THAT(ev, Contains("\"event\":\"resume\""));
  // The checkpoint layout is the MASAC trainer's.
  for (const char* f : {"learner.safetensors", "rollout.safetensors", "state.json"})
    CHECK(fs::exists(Latest(dir + "/split") + "/" + f));
}

TEST_CASE("coopnav-train --resume continues a MAPPO run exactly (TrainFromConfig)", "[train][mappo][resume]") {
  const std::string dir = test::TempDir("mappo_resume_cli");
  MappoTrainConfig c = TinyMappo(dir, /*value_norm=*/true);
  c.episodes = 5;
  const std::string text = MappoTrainConfigToJson(c);
  TrainRunOptions straight;
  straight.episodes = 5;
  TrainFromConfig(text, "cfg.json", dir + "/straight", straight);
  TrainRunOptions half;
  half.episodes = 2;
  TrainFromConfig(text, "cfg.json", dir + "/split", half);
  TrainRunOptions resume;
  resume.resume = true;
  resume.episodes = 5;
  resume.seed = 99;  // ignored on resume, as for MASAC
  int first_episode = -1;
  const TrainRunSummary s = TrainFromConfig("", "", dir + "/split", resume, nullptr, [&](const TrainProgress& p) {
    if (first_episode < 0) first_episode = p.first_episode;
  });
  CHECK(s.algorithm == "mappo");
  CHECK(s.episodes == 5);
  CHECK(first_episode == 2);
  CHECK(ReadFile(dir + "/split/policy.safetensors") == ReadFile(dir + "/straight/policy.safetensors"));
  CHECK(LogWithoutSeconds(dir + "/split/episodes.csv") == LogWithoutSeconds(dir + "/straight/episodes.csv"));
}

TEST_CASE("A corrupt or mismatched MAPPO checkpoint is refused naming the file", "[train][mappo][resume]") {
  const std::string dir = test::TempDir("mappo_bad_checkpoint");
  const MappoTrainConfig c = TinyMappo(dir, /*value_norm=*/false);
  const std::string run = dir + "/run";
  {
    MappoTrainer t(c, dir + "/empty");
    CHECK_THROWS_WITH(t.Resume(), Contains(dir + "/empty") && Contains("LATEST is missing"));
  }
  {
    MappoTrainer t(c, run);
    t.Run(3);
  }
  const std::string ckpt = Latest(run);
  auto refused = [&](const MappoTrainConfig& config, const std::string& file, const std::string& what) {
    MappoTrainer t(config, run);
    CHECK_THROWS_WITH(t.Resume(), Contains(file) && Contains(what));
  };
  // Checksummed files: a flipped byte in a tensor file, an edited state.json.
  for (const char* f : {"learner.safetensors", "rollout.safetensors"}) {
    const std::string path = ckpt + "/" + f;
    const std::string good = ReadFile(path);
    std::string bad = good;
    bad[bad.size() / 2] ^= 0x5a;
    WriteFileAtomic(path, bad);
    refused(c, path, "checksum mismatch");
    WriteFileAtomic(path, good.substr(0, good.size() / 2));  // truncated
    refused(c, path, "checksum mismatch");
    WriteFileAtomic(path, good);
  }
  const std::string state_path = ckpt + "/state.json", state = ReadFile(state_path);
  const std::size_t at = state.find("\"env_steps\": ");
  REQUIRE(at != std::string::npos);
  std::string edited = state;
  edited.insert(at + 13, "1");
  WriteFileAtomic(state_path, edited);
  refused(c, state_path, "checksum mismatch");
  WriteFileAtomic(state_path, "{\"state\": ");
  refused(c, state_path, "state.json");
  WriteFileAtomic(state_path, state);
  WriteFileAtomic(run + "/LATEST", "../elsewhere\n");
  refused(c, run + "/LATEST", "not a checkpoint name");
  WriteFileAtomic(run + "/LATEST", fs::path(ckpt).filename().string() + "\n");
  // A config that does not fit the checkpoint: other network sizes, value_norm or recurrent switched on.
  MappoTrainConfig wider = c;
  wider.rl.hidden = 32;
  refused(wider, ckpt + "/learner.safetensors", "actor0");
  MappoTrainConfig normed = c;
  normed.rl.value_norm = true;
  refused(normed, ckpt + "/learner.safetensors", "missing tensor value_norm");
  MappoTrainConfig recurrent = c;
  recurrent.rl.recurrent = true;
  refused(recurrent, ckpt + "/learner.safetensors", "holds an MLP MAPPO learner but this config has rl.recurrent on");
  // A MASAC checkpoint is not a MAPPO one.
  {
    const TrainConfig masac = test::TinyConfig(dir);
    Trainer m(masac, dir + "/masac");
    m.Run(1);
  }
  MappoTrainer t(c, dir + "/masac");
  CHECK_THROWS_WITH(t.Resume(), Contains("state.json") && Contains("not a MAPPO checkpoint"));
  // And the good checkpoint still resumes.
  MappoTrainer ok(c, run);
  ok.Resume();
  CHECK(ok.counters().episode == 3);
}

TEST_CASE("A stop request checkpoints a MAPPO run without the episode it cut off", "[train][mappo][resume]") {
  // The rollout drops an unfinished episode, and only that.
  MappoRolloutBuffer buffer(1);
  RlMatrix o = RlMatrix::Zero(1, kObsDim), u = RlMatrix::Zero(1, 3), lp = RlMatrix::Zero(1, 1);
  std::vector<char> active{1};
  for (int t = 0; t < 5; ++t) buffer.Add(MappoStep{&o, &o, &u, &lp, &active, 1.0f, false, /*end=*/t == 1});
  CHECK_FALSE(buffer.complete());
  buffer.DropUnfinishedEpisode();
  CHECK(buffer.size() == 2);
  CHECK(buffer.complete());
  buffer.DropUnfinishedEpisode();
  CHECK(buffer.size() == 2);
  // The trainer: a stop after episode 3 interrupts episode 4 at its first step.
  const std::string dir = test::TempDir("mappo_interrupt");
  const MappoTrainConfig c = TinyMappo(dir, /*value_norm=*/true);
  std::atomic<bool> stop{false};
  {
    MappoTrainer t(c, dir + "/run");
    const TrainRunSummary s = t.Run(0, &stop, [&](const TrainEpisodeLog& l) {
      if (l.episode == 3) stop.store(true);
    });
    CHECK(s.interrupted);
    CHECK(s.episodes == 3);
  }
  CHECK(fs::exists(Latest(dir + "/run") + "/rollout.safetensors"));
  MappoTrainer resumed(c, dir + "/run");
  resumed.Resume();
  CHECK(resumed.counters().episode == 3);
  CHECK(resumed.Run(6).episodes == 6);
  CHECK(Lines(dir + "/run/episodes.csv").size() == 7);
}
