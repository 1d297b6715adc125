#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/rl/masac.hpp"
#include "coopnav/train/trainer.hpp"
#include "support/tiny_trainer.hpp"

using namespace coopnav;
namespace fs = std::filesystem;

using coopnav::test::TempDir;
using coopnav::test::TinyConfig;

TEST_CASE("Training writes the run directory: config, episode log, events, checkpoint, policy", "[train][trainer]") {
  const std::string dir = TempDir("smoke");
  const TrainConfig c = TinyConfig(dir);
  Trainer trainer(c, dir + "/run");
  const TrainRunSummary s = trainer.Run();
  CHECK(s.episodes == 6);
  CHECK(s.env_steps > 0);
  CHECK(s.updates > 0);
  for (const char* f : {"config.json", "episodes.csv", "events.jsonl", "LATEST", "policy.safetensors"})
    CHECK(fs::exists(dir + "/run/" + std::string(f)));
  // Header + one row per episode.
  std::ifstream csv(dir + "/run/episodes.csv");
  int lines = 0;
  for (std::string l; std::getline(csv, l);) ++lines;
  CHECK(lines == 7);
  // Evaluations every 3 episodes were logged.
  const std::string events = ReadFile(dir + "/run/events.jsonl");
  CHECK(events.find("\"event\":\"evaluation\"") != std::string::npos);
  // The resolved config reads back.
  const TrainConfig back = LoadTrainConfig(dir + "/run/config.json");
  CHECK(back.rl.hidden == 16);
  CHECK(back.curriculum.stages == c.curriculum.stages);
  // The final policy loads for evaluation.
  TrainConfig loaded;
  auto learner = LoadTrainedLearner(dir + "/run", &loaded);
  CHECK(learner->num_agents() == 2);
}

TEST_CASE("The same seed gives the same training trace and a different seed does not", "[train][trainer][determinism]") {
  const std::string dir = TempDir("determinism");
  const TrainConfig c = TinyConfig(dir);
  Trainer a(c, dir + "/a"), b(c, dir + "/b");
  a.Run(4);
  b.Run(4);
  CHECK(a.ParameterHash() == b.ParameterHash());
  CHECK(a.counters().env_steps == b.counters().env_steps);
  TrainConfig c2 = c;
  c2.seed = 8;
  Trainer d(c2, dir + "/d");
  d.Run(4);
  CHECK(d.ParameterHash() != a.ParameterHash());
}

TEST_CASE("A run of 2n episodes equals n, checkpoint, resume, n more", "[train][trainer][resume]") {
  const int threads = GENERATE(1, 2);  // actor updates on one thread, and one per agent
  const std::string dir = TempDir("resume" + std::to_string(threads));
  TrainConfig c = TinyConfig(dir);
  c.rl.threads = threads;
  // Keep the evaluation schedule out of the comparison's way: the resumed run's startup
  // evaluation and prefill change the buffers, as Algorithm 1 prescribes; with nothing mastered
  // they are no-ops, which holds here because the tiny policy never passes.
  Trainer straight(c, dir + "/straight");
  straight.Run(6);
  {
    Trainer first(c, dir + "/split");
    first.Run(3);
  }
  Trainer second(c, dir + "/split");
  second.Resume();
  CHECK(second.counters().episode == 3);
  second.Run(6);
  CHECK(second.counters().episode == 6);
  CHECK(second.counters().env_steps == straight.counters().env_steps);
  CHECK(second.counters().updates == straight.counters().updates);
  CHECK(second.ParameterHash() == straight.ParameterHash());
  CHECK(ReadFile(dir + "/split/episodes.csv").size() > 0);
}

TEST_CASE("A stop request saves a checkpoint and returns", "[train][trainer][interrupt]") {
  const std::string dir = TempDir("interrupt");
  const TrainConfig c = TinyConfig(dir);
  Trainer trainer(c, dir + "/run");
  std::atomic<bool> stop{false};
  const TrainRunSummary s = trainer.Run(0, &stop, [&](const TrainEpisodeLog& l) {
    if (l.episode == 2) stop.store(true);
  });
  CHECK(s.interrupted);
  CHECK(s.episodes == 2);
  Trainer resumed(c, dir + "/run");
  resumed.Resume();
  CHECK(resumed.counters().episode == 2);
}

TEST_CASE("A stop raised as the last episode ends leaves a finished run, final evaluations included", "[train][trainer][interrupt]") {
  const std::string dir = TempDir("stop_at_end");
  TrainConfig c = TinyConfig(dir);
  c.train.final_eval = {c.curriculum.stages.front()};
  Trainer trainer(c, dir + "/run");
  std::atomic<bool> stop{false};
  const TrainRunSummary s = trainer.Run(0, &stop, [&](const TrainEpisodeLog& l) {
    if (l.episode == c.episodes) stop.store(true);
  });
  CHECK_FALSE(s.interrupted);
  CHECK(s.episodes == c.episodes);
  CHECK(ReadFile(dir + "/run/events.jsonl").find("\"final_evaluation\"") != std::string::npos);
}

TEST_CASE("A resume drops the events a killed run logged after its checkpoint", "[train][trainer][resume]") {
  const std::string dir = TempDir("events_trim");
  const TrainConfig c = TinyConfig(dir);
  {
    Trainer t(c, dir + "/run");
    t.Run(3);  // the last checkpoint is episode 3's
  }
  const std::string path = dir + "/run/events.jsonl";
  std::string latest = ReadFile(dir + "/run/LATEST");
  while (!latest.empty() && latest.back() == '\n') latest.pop_back();
  const std::string before = ReadFile(path);
  const std::size_t at = before.rfind("\"event\":\"checkpoint\"");
  REQUIRE(at != std::string::npos);
  REQUIRE(before.find(latest, at) != std::string::npos);  // the last checkpoint event is LATEST's
  const std::string upto = before.substr(0, before.find('\n', at) + 1);
  // What later runs killed before their next checkpoint could leave: a resume's own events at the
  // same episode, a pass, an event logged mid-episode, and a half-written line.
  const std::string later = R"({"checkpoint":"x","episode":3,"event":"resume"})" "\n"
                            R"({"episode":3,"event":"startup_evaluation","reinstated":[],"results":[]})" "\n"
                            R"({"event":"evaluation","episode":5,"stage":"x","eta":1,"xi":0,"passed":true})" "\n"
                            R"({"event":"nonfinite_update","episode":3,"update":999999})" "\n"
                            R"({"event":"checkpo)";
  auto check_trimmed = [&](const std::string& log, const std::string& expected_start) {
    WriteFileAtomic(path, log);
    Trainer resumed(c, dir + "/run");
    resumed.Resume();
    const std::string after = ReadFile(path);
    CHECK(after.rfind(expected_start, 0) == 0);
    const std::string rest = after.substr(expected_start.size());
    // Only this resume's two events follow, and every line is whole JSON.
    CHECK(std::count(rest.begin(), rest.end(), '\n') == 2);
    CHECK(rest.substr(0, rest.find('\n')).find("\"event\":\"resume\"") != std::string::npos);
    CHECK(after.find("999999") == std::string::npos);
    CHECK(after.find("checkpo{") == std::string::npos);
    CHECK(after.find("\"episode\":5") == std::string::npos);
  };
  SECTION("cut after the checkpoint's own event") { check_trimmed(before + later, upto); }
  SECTION("without that event, by episode and update") {
    // Drop the checkpoint events: the rule falls back to episode <= 3 and update <= the state's.
    std::string no_checkpoint_events;
    for (std::size_t b = 0, e; (e = before.find('\n', b)) != std::string::npos; b = e + 1) {
      const std::string line = before.substr(b, e - b + 1);
      if (line.find("\"event\":\"checkpoint\"") == std::string::npos) no_checkpoint_events += line;
    }
    check_trimmed(no_checkpoint_events + R"({"event":"evaluation","episode":5,"passed":false})" "\n" +
                      R"({"event":"nonfinite_update","episode":3,"update":999999})" "\n",
                  no_checkpoint_events);
  }
}

TEST_CASE("Corrupted checkpoints are refused with a clear message", "[train][trainer][checkpoint]") {
  const std::string dir = TempDir("corrupt");
  const TrainConfig c = TinyConfig(dir);
  {
    Trainer t(c, dir + "/run");
    t.Run(2);
  }
  const std::string ckpt = dir + "/run/" + [&] {
    std::string n = ReadFile(dir + "/run/LATEST");
    n.pop_back();
    return n;
  }();
  SECTION("edited state") {
    std::string state = ReadFile(ckpt + "/state.json");
    state.replace(state.find("\"episode\": 2"), 12, "\"episode\": 9");
    WriteFileAtomic(ckpt + "/state.json", state);
    Trainer t(c, dir + "/run");
    REQUIRE_THROWS_WITH(t.Resume(), Catch::Contains("state.json: checksum mismatch"));
  }
  SECTION("bit flip in the weights") {
    std::string w = ReadFile(ckpt + "/learner.safetensors", std::size_t{1} << 30);
    w[w.size() - 5] ^= 0x10;
    WriteFileAtomic(ckpt + "/learner.safetensors", w);
    Trainer t(c, dir + "/run");
    REQUIRE_THROWS_WITH(t.Resume(), Catch::Contains("learner.safetensors: checksum mismatch"));
  }
  SECTION("truncated buffers") {
    std::string b = ReadFile(ckpt + "/buffers.safetensors", std::size_t{1} << 30);
    WriteFileAtomic(ckpt + "/buffers.safetensors", b.substr(0, b.size() / 2));
    Trainer t(c, dir + "/run");
    REQUIRE_THROWS_WITH(t.Resume(), Catch::Contains("buffers.safetensors: checksum mismatch"));
  }
  SECTION("a different architecture") {
    TrainConfig other = c;
    other.rl.hidden = 24;
    Trainer t(other, dir + "/run");
    REQUIRE_THROWS_AS(t.Resume(), Error);
  }
  SECTION("no checkpoint at all") {
    Trainer t(c, dir + "/empty");
    REQUIRE_THROWS_WITH(t.Resume(), Catch::Contains("no checkpoint to resume from"));
  }
}

TEST_CASE("A non-finite network is never checkpointed", "[train][trainer][checkpoint]") {
  const std::string dir = TempDir("nonfinite");
  const TrainConfig c = TinyConfig(dir);
  Trainer t(c, dir + "/run");
  t.Run(2);
  const std::string latest = ReadFile(dir + "/run/LATEST");
  t.learner().policy(0).network().NamedParameters().front().parameter->value(0, 0) = NAN;
  REQUIRE_THROWS_WITH(t.SaveCheckpoint(), Catch::Contains("refusing to checkpoint") && Catch::Contains("non-finite"));
  CHECK(ReadFile(dir + "/run/LATEST") == latest);  // the good checkpoint is still the newest
}

TEST_CASE("Training configs parse strictly and the shipped ones load", "[train][config]") {
  std::vector<std::string> shipped = {"quick.json", "paper.json", "curriculum.json", "variants/standard_masac.json",
                                      "variants/wo_intervention.json", "variants/wo_demo.json", "variants/wo_moe.json",
                                      "safety.json", "variety.json", "stall.json", "escape.json"};
  for (const auto& e : fs::directory_iterator(std::string(COOPNAV_SOURCE_DIR) + "/data/configs/trials"))
    shipped.push_back("trials/" + e.path().filename().string());
  CHECK(shipped.size() >= 11);
  for (const std::string& f : shipped) {
    INFO(f);
    const TrainConfig c = LoadTrainConfig(std::string(COOPNAV_SOURCE_DIR) + "/data/configs/" + f);
    CHECK(c.rl.window == c.task.obs.history);
  }
  const TrainConfig standard = LoadTrainConfig(std::string(COOPNAV_SOURCE_DIR) + "/data/configs/variants/standard_masac.json");
  CHECK_FALSE(standard.rl.moe);
  CHECK_FALSE(standard.rl.bc);
  CHECK_FALSE(standard.task.intervention.enabled);
  CHECK_FALSE(standard.curriculum.safety_condition);
  REQUIRE_THROWS_WITH(ParseTrainConfig(R"({"rl":{"hidden":-3}})", "t.json"), Catch::Contains("t.json: /rl"));
  REQUIRE_THROWS_WITH(ParseTrainConfig(R"({"curriculum":{"p_hist":2}})", "t.json"), Catch::Contains("/curriculum/p_hist"));
  REQUIRE_THROWS_WITH(ParseTrainConfig(R"({"bogus":1})", "t.json"), Catch::Contains("/bogus: unknown key"));
  REQUIRE_THROWS_WITH(ParseTrainConfig(R"({"curriculum":{"variety":["maze_01","generated:basic:3-1"]}})", "t.json"),
                      Catch::Contains("t.json: /curriculum/variety/1"));
  const TrainConfig variety = LoadTrainConfig(std::string(COOPNAV_SOURCE_DIR) + "/data/configs/variety.json");
  CHECK(variety.curriculum.variety_share > 0.0);
  CHECK(variety.task.safety.enabled);
  CHECK(LoadTrainConfig(std::string(COOPNAV_SOURCE_DIR) + "/data/configs/stall.json").task.intervention.diagnosis.stall);
  CHECK_FALSE(LoadTrainConfig(std::string(COOPNAV_SOURCE_DIR) + "/data/configs/safety.json").task.intervention.diagnosis.stall);
  const TrainConfig escape = LoadTrainConfig(std::string(COOPNAV_SOURCE_DIR) + "/data/configs/escape.json");
  CHECK((escape.task.intervention.diagnosis.stall && escape.task.intervention.escape.score.openings && escape.task.intervention.schedule.sight_beyond_range &&
         escape.task.safety.enabled));
  const TrainConfig doors = LoadTrainConfig(std::string(COOPNAV_SOURCE_DIR) + "/data/configs/doors.json");
  CHECK((doors.task.intervention.diagnosis.stall && doors.task.intervention.escape.score.openings && doors.task.intervention.schedule.sight_beyond_range &&
         doors.task.safety.enabled));
  CHECK(doors.task.intervention.escape.score.openings->half_width == 0.35);
  CHECK(doors.task.intervention.schedule.approach->clearance == 4.0);
  const TrainConfig plan = LoadTrainConfig(std::string(COOPNAV_SOURCE_DIR) + "/data/configs/plan.json");
  CHECK((plan.task.intervention.planner->cell == 0.25 && plan.task.intervention.schedule.graded_release &&
         plan.task.intervention.schedule.approach->clearance == 4.0 && plan.task.intervention.diagnosis.stall &&
         plan.task.safety.enabled));
  const TrainConfig passage = LoadTrainConfig(std::string(COOPNAV_SOURCE_DIR) + "/data/configs/passage.json");
  CHECK(passage.task.obs.passage_half_width == 0.35);
  CHECK((passage.task.intervention.diagnosis.stall && passage.task.safety.enabled && !passage.task.intervention.escape.score.openings));
  REQUIRE_THROWS_WITH(ParseTrainConfig(R"({"rl":{"window":8}})", "t.json"), Catch::Contains("must equal obs.history"));
  const TrainConfig round = ParseTrainConfig(TrainConfigToJson(TrainConfig{}), "round.json");
  CHECK(round.rl.hidden == 128);
}

namespace {

struct EpisodeRow {
  int steps = 0;
  int collisions = 0;
};

// (steps, collisions) of every training episode in a run directory's episodes.csv.
std::vector<EpisodeRow> ReadEpisodeRows(const std::string& run) {
  std::ifstream csv(run + "/episodes.csv");
  std::string line;
  std::getline(csv, line);  // header: episode,stage,scenario,variant,steps,team_return,all_arrived,collisions,...
  std::vector<EpisodeRow> rows;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    rows.push_back({std::stoi(f.at(4)), std::stoi(f.at(7))});
  }
  return rows;
}

}  // namespace

TEST_CASE("train.terminate_on_collision ends training episodes at the first collision, not evaluations", "[train][trainer]") {
  const std::string dir = TempDir("terminate_on_collision");
  TrainConfig c = TinyConfig(dir);
  // A corridor 1.6 m wide and 2.12 m high (0.5 m of clearance on each side of a UAV, 0.02 m
  // above it at the take-off altitude): random actions touch it, and so does a fresh policy.
  const std::string corridor = dir + "/corridor.json";
  WriteFileAtomic(corridor, R"({"name":"corridor","type":"basic","bounds":{"min":[0,0,0],"max":[12,1.6,2.12]},
    "max_steps":80,"obstacles":[],"pairs":[{"starts":[[1,0.8],[4,0.8]],"goals":[[11,0.8],[8,0.8]]}]})");
  c.curriculum.stages = {corridor};
  c.episodes = 12;
  c.rl.warmup_steps = 100000;  // uniform random actions throughout
  Trainer off(c, dir + "/off");
  off.Run();
  c.train.terminate_on_collision = true;
  Trainer on(c, dir + "/on");
  on.Run();
  CHECK(LoadTrainConfig(dir + "/on/config.json").train.terminate_on_collision);

  // Without the option an episode goes on after a contact and collects many events; with it,
  // an episode ends in the step of its first collision: at most one event per agent and type.
  const int max_events_in_one_step = 2 * kNumCollisionTypes;
  int off_many = 0, on_collided = 0;
  for (const EpisodeRow& r : ReadEpisodeRows(dir + "/off")) off_many += r.collisions > max_events_in_one_step;
  for (const EpisodeRow& r : ReadEpisodeRows(dir + "/on")) {
    CHECK(r.collisions <= max_events_in_one_step);
    on_collided += r.collisions > 0;
  }
  REQUIRE(off_many > 0);
  CHECK(on_collided > 0);

  // Evaluations keep S2 (collisions do not end an episode): two fresh trainers with the same
  // seed, the option on and off, evaluate identically, collisions and episode lengths included.
  TrainConfig fresh = TinyConfig(dir);
  Trainer eval_off(fresh, dir + "/eval_off");
  fresh.train.terminate_on_collision = true;
  Trainer eval_on(fresh, dir + "/eval_on");
  const MetricSummary a = eval_off.Evaluate(corridor, 4, 11);
  const MetricSummary b = eval_on.Evaluate(corridor, 4, 11);
  INFO("evaluation: " << a.collision_episodes << " collision episodes, mean length " << a.episode_length);
  REQUIRE(a.collision_episodes > 0);  // there was something to end
  CHECK(a.collision_episodes == b.collision_episodes);
  CHECK(a.episode_length == b.episode_length);
  CHECK(a.terminal_distance == b.terminal_distance);
}

TEST_CASE("train.max_episode_steps truncates training episodes only", "[train][trainer]") {
  const std::string dir = TempDir("max_episode_steps");
  TrainConfig c = TinyConfig(dir);
  c.episodes = 4;
  c.rl.warmup_steps = 100000;  // random actions: no episode arrives within the cap
  c.train.max_episode_steps = 7;
  Trainer capped(c, dir + "/capped");
  capped.Run();
  CHECK(LoadTrainConfig(dir + "/capped/config.json").train.max_episode_steps == 7);
  const std::vector<EpisodeRow> rows = ReadEpisodeRows(dir + "/capped");
  REQUIRE(rows.size() == 4);
  for (const EpisodeRow& r : rows) CHECK(r.steps <= 7);
  // Evaluations keep the scenario's horizon: the same evaluation with and without the cap.
  TrainConfig fresh = TinyConfig(dir);
  Trainer eval_full(fresh, dir + "/eval_full");
  fresh.train.max_episode_steps = 7;
  Trainer eval_capped(fresh, dir + "/eval_capped");
  const MetricSummary a = eval_full.Evaluate(fresh.curriculum.stages.front(), 2, 11);
  const MetricSummary b = eval_capped.Evaluate(fresh.curriculum.stages.front(), 2, 11);
  CHECK(a.episode_length > 7);
  CHECK(a.episode_length == b.episode_length);
  CHECK(a.terminal_distance == b.terminal_distance);
}

// Replaces the stages by two whose thresholds every evaluation meets (eta >= 0, xi <= 1): with
// TinyConfig's evaluation interval, passes at the evaluations of episodes 3 and 6.
void UseAlwaysPassingStages(const std::string& dir, TrainConfig* c) {
  c->curriculum.stages.clear();
  for (const char* name : {"always_a", "always_b"}) {
    const std::string path = dir + "/" + name + ".json";
    WriteFileAtomic(path, std::string(R"({"name":")") + name + R"(","type":"basic","bounds":{"min":[0,0,0],"max":[12,12,3]},
      "max_steps":20,"obstacles":[],"curriculum":{"tau_eta":0,"tau_xi":1},
      "pairs":[{"starts":[[2,3],[2,9]],"goals":[[10,3],[10,9]]}]})");
    c->curriculum.stages.push_back(path);
  }
}

TEST_CASE("curriculum.lr_decay scales the learning rates after every pass, and resume restores it", "[train][trainer][resume]") {
  const std::string dir = TempDir("lr_decay");
  TrainConfig c = TinyConfig(dir);
  UseAlwaysPassingStages(dir, &c);
  c.curriculum.lr_decay = 0.5;
  c.curriculum.lr_min_scale = 0.3;
  c.episodes = 10;
  {
    Trainer t(c, dir + "/run");
    CHECK(t.learner().learning_rate_scale() == 1.0f);
    t.Run(4);  // one pass (episode 3)
    CHECK(t.learner().learning_rate_scale() == 0.5f);
    t.SaveCheckpoint();
  }
  Trainer resumed(c, dir + "/run");
  resumed.Resume();
  CHECK(resumed.learner().learning_rate_scale() == 0.5f);
  resumed.Run();  // second pass (episode 6): 0.25, floored at 0.3; the curriculum is complete
  CHECK(resumed.curriculum().finished());
  CHECK(resumed.learner().learning_rate_scale() == Approx(0.3f));
  const std::string events = ReadFile(dir + "/run/events.jsonl");
  CHECK(events.find("\"lr_scale\":0.5") != std::string::npos);
  // The resume's startup evaluation re-checked the mastered stage and logged its result.
  const auto startup = events.find("\"event\":\"startup_evaluation\"");
  REQUIRE(startup != std::string::npos);
  const std::string startup_line = events.substr(events.rfind('\n', startup) + 1, events.find('\n', startup) - events.rfind('\n', startup) - 1);
  CHECK(startup_line.find("\"results\":[{\"eta\":") != std::string::npos);
  CHECK(startup_line.find("always_a.json") != std::string::npos);
  CHECK(events.find("\"lr_scale\":0.3") != std::string::npos);
  // Each pass kept the policy that passed, named by the stage file's stem, loadable for eval.
  CHECK(events.find("\"policy\":\"passes/always_a-episode-3.safetensors\"") != std::string::npos);
  for (const char* kept : {"/run/passes/always_a-episode-3.safetensors", "/run/passes/always_b-episode-6.safetensors"}) {
    INFO(kept);
    REQUIRE(fs::exists(dir + kept));
    TrainConfig loaded;
    CHECK(LoadTrainedLearner(dir + kept, &loaded)->num_agents() == 2);
  }
}

TEST_CASE("Pass policies: none without train.keep_pass_policies, and never a non-finite one", "[train][trainer][checkpoint]") {
  const std::string dir = TempDir("pass_policies");
  TrainConfig c = TinyConfig(dir);
  UseAlwaysPassingStages(dir, &c);
  c.episodes = 10;
  SECTION("switched off") {
    c.train.keep_pass_policies = false;
    Trainer t(c, dir + "/run");
    t.Run();
    CHECK(t.curriculum().finished());
    CHECK_FALSE(fs::exists(dir + "/run/passes"));
    CHECK(ReadFile(dir + "/run/events.jsonl").find("\"policy\"") == std::string::npos);
  }
  SECTION("a non-finite critic at the pass") {
    c.train.checkpoint_interval = 100;  // the pass (episode 3) comes before any periodic checkpoint
    Trainer t(c, dir + "/run");
    t.Run(2);
    t.learner().critic().NamedParameters().front().parameter->value(0, 0) = NAN;  // the actor still flies
    REQUIRE_THROWS_WITH(t.Run(4), Catch::Contains("refusing to save the policy of the pass at episode 3") &&
                                       Catch::Contains("non-finite"));
    CHECK_FALSE(fs::exists(dir + "/run/passes/always_a-episode-3.safetensors"));
  }
}

TEST_CASE("A pass prefills K_prefill episodes of every mastered stage into the replay buffer", "[train][trainer][curriculum]") {
  const std::string dir = TempDir("prefill");
  TrainConfig c = TinyConfig(dir);
  UseAlwaysPassingStages(dir, &c);  // 20-step episodes that never arrive (8 m to fly in 20 steps)
  c.curriculum.prefill_episodes = 2;
  c.episodes = 4;
  Trainer t(c, dir + "/run");
  t.Run();
  // Episodes 1-3 fill 3 x 20 transitions; the pass at episode 3 masters always_a and prefills
  // 2 x 20 more; episode 4 (always_b, or always_a with p_hist) adds 20.
  const std::string events = ReadFile(dir + "/run/events.jsonl");
  CHECK(events.find(R"("episodes":2,"event":"prefill","replay_size":100,"stage":")") != std::string::npos);
  // episodes.csv: replay_size (column 19) after episodes 3 and 4.
  const std::string csv = ReadFile(dir + "/run/episodes.csv");
  std::vector<std::string> rows;
  for (std::size_t b = 0, e; (e = csv.find('\n', b)) != std::string::npos; b = e + 1) rows.push_back(csv.substr(b, e - b));
  REQUIRE(rows.size() == 5);
  auto replay_size = [](const std::string& row) {
    std::size_t at = 0;
    for (int k = 0; k < 18; ++k) at = row.find(',', at) + 1;
    return std::stoi(row.substr(at, row.find(',', at) - at));
  };
  CHECK(replay_size(rows[3]) == 60);
  CHECK(replay_size(rows[4]) == 120);
}

// (stage, scenario) columns of every training episode.
std::vector<std::pair<std::string, std::string>> ReadStageScenario(const std::string& run) {
  std::ifstream csv(run + "/episodes.csv");
  std::string line;
  std::getline(csv, line);
  std::vector<std::pair<std::string, std::string>> rows;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    rows.emplace_back(f.at(1), f.at(2));
  }
  return rows;
}

TEST_CASE("curriculum.variety flies generated mazes of the reached stage types only, and off changes nothing", "[train][trainer][variety]") {
  const std::string dir = TempDir("variety");
  TrainConfig c = TinyConfig(dir);  // one stage, type basic
  c.episodes = 10;
  c.train.max_episode_steps = 8;
  c.curriculum.variety = {"generated:basic:1-2", "generated:local_optima:1"};
  c.curriculum.variety_share = 0.6;
  Trainer trainer(c, dir + "/on");
  trainer.Run();
  int variety = 0;
  for (const auto& [stage, scenario] : ReadStageScenario(dir + "/on")) {
    CHECK(stage == c.curriculum.stages.front());  // the stage being learned
    CHECK(scenario.find("local_optima") == std::string::npos);  // no local_optima stage reached
    if (scenario != "tiny") {
      CHECK((scenario == "generated:basic:1" || scenario == "generated:basic:2"));
      ++variety;
    }
  }
  CHECK(variety > 0);
  CHECK(variety < 10);
  CHECK(LoadTrainConfig(dir + "/on/config.json").curriculum.variety == c.curriculum.variety);

  // Off (share 0, or no pools): no draw, the same run as without the fields.
  TrainConfig plain = TinyConfig(dir);
  plain.episodes = 4;
  Trainer a(plain, dir + "/plain");
  a.Run();
  plain.curriculum.variety = {"generated:basic:1"};
  plain.curriculum.variety_share = 0.0;
  Trainer b(plain, dir + "/share0");
  b.Run();
  CHECK(a.ParameterHash() == b.ParameterHash());
  CHECK(ReadStageScenario(dir + "/plain") == ReadStageScenario(dir + "/share0"));

  // A malformed pool is refused when the trainer is built, naming it.
  TrainConfig bad = TinyConfig(dir);
  bad.curriculum.variety = {"generated:basic:9-1"};
  try {
    Trainer t(bad, dir + "/bad");
    FAIL("expected an error");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("generated:basic:9-1") != std::string::npos);
  }
}

TEST_CASE("A team trains on the guided observation, its policy records the layout, and a paper config refuses it", "[train][trainer][guided]") {
  const std::string dir = TempDir("guided");
  TrainConfig c = TinyConfig(dir);
  c.task.obs.guide.emplace();
  c.task.obs.scan.emplace();
  c.task.obs.teammates.emplace();
  Trainer trainer(c, dir + "/run");
  const TrainRunSummary s = trainer.Run();
  CHECK(s.updates > 0);
  const std::string layout = ObservationLayout(c.task.obs).Describe();
  CHECK(nn::LoadSafetensors(dir + "/run/policy.safetensors").metadata.at("obs_layout") == layout);
  TrainConfig loaded;
  auto learner = LoadTrainedLearner(dir + "/run", &loaded);
  CHECK(learner->obs_layout().Describe() == layout);
  CHECK(loaded.task.obs.scan->sectors == kDefaultFineSectors);
  Rng rng(1);
  MasacLearner paper(c.rl, 2, rng);
  CHECK_THROWS_WITH(paper.Load(dir + "/run/policy.safetensors"), Catch::Contains("trained on the observation layout " + layout));
}

TEST_CASE("rl.warmup_policy follower flies the warm-up with the planner follower, whose joint arrivals fill the cooperative demo buffer", "[train][trainer][warmup]") {
  // The tiny arena (12 x 12 m, one box, 40 steps): the follower reaches both goals, uniform
  // actions do not.
  auto run = [](const char* name, WarmupPolicy warmup) {
    const std::string dir = TempDir(name);
    TrainConfig c = TinyConfig(dir);
    c.episodes = 3;
    c.rl.warmup_steps = 1000;  // every step of the 3 episodes
    c.rl.warmup_policy = warmup;
    c.sim.max_steps = 60;
    Trainer trainer(c, dir + "/run");
    trainer.Run();
    std::ifstream csv(dir + "/run/episodes.csv");
    std::string header, row;
    std::getline(csv, header);
    std::vector<std::string> names, last;
    for (std::stringstream h(header); std::getline(h, row, ',');) names.push_back(row);
    int arrived = 0;
    while (std::getline(csv, row)) {
      last.clear();
      for (std::stringstream r(row); std::getline(r, header, ',');) last.push_back(header);
      arrived += std::stoi(last[static_cast<std::size_t>(std::find(names.begin(), names.end(), "all_arrived") - names.begin())]);
    }
    const int coop = std::stoi(last[static_cast<std::size_t>(std::find(names.begin(), names.end(), "coop_occupancy") - names.begin())]);
    return std::make_pair(arrived, coop);
  };
  const auto follower = run("warmup_follower", WarmupPolicy::kFollower);
  const auto random = run("warmup_random", WarmupPolicy::kRandom);
  CHECK(follower.first == 3);
  CHECK(follower.second > 0);
  CHECK(random.first == 0);
  CHECK(random.second == 0);
  CHECK(ParseTrainConfig(R"({"rl": {"warmup_policy": "follower"}})", "t").rl.warmup_policy == WarmupPolicy::kFollower);
  CHECK_THROWS_WITH(ParseTrainConfig(R"({"rl": {"warmup_policy": "greedy"}})", "t.json"), Catch::Contains("warmup_policy"));
}
