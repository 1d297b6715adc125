// The training runs' one record per episode and one summary per run (coopnav/train/progress.hpp):
// the episodes.csv header and row either algorithm writes, a column looked up by name, and the
// "end" event.
#include <catch2/catch.hpp>

#include "coopnav/core/error.hpp"
#include "coopnav/train/progress.hpp"
#include "train/run_directory.hpp"

using namespace coopnav;
using Catch::Matchers::Contains;

namespace {
TrainEpisodeLog SampleLog() {
  TrainEpisodeLog l;
  l.episode = 7;
  l.stage = "maze_01";
  l.scenario = "maze_02";
  l.variant = "pair_1";
  l.steps = 120;
  l.team_return = -3.25;
  l.all_arrived = true;
  l.collisions = 2;
  l.intervention_rate = 0.125;
  l.recent_eta = 0.5;
  l.recent_xi = 0.25;
  l.env_steps = 4000;
  l.updates = 31;
  l.learner = {{"critic_loss", false, 0.0625}, {"replay_size", true, 2000000.0}};
  l.seconds = 1.5;
  return l;
}
}  // namespace

TEST_CASE("episodes.csv: the shared columns, the algorithm's own, then seconds", "[train][progress]") {
  const TrainEpisodeLog l = SampleLog();
  CHECK(detail::EpisodesCsvHeader(l.learner) ==
        "episode,stage,scenario,variant,steps,team_return,all_arrived,collisions,intervention_rate,recent_eta,recent_xi,"
        "env_steps,updates,critic_loss,replay_size,seconds");
  // A count stays a whole number (a double would print 2e+06).
  CHECK(detail::EpisodesCsvRow(l) == "7,maze_01,maze_02,pair_1,120,-3.25,1,2,0.125,0.5,0.25,4000,31,0.0625,2000000,1.5\n");
  CHECK(detail::EpisodesCsvHeader({}) ==
        "episode,stage,scenario,variant,steps,team_return,all_arrived,collisions,intervention_rate,recent_eta,recent_xi,"
        "env_steps,updates,seconds");
}

TEST_CASE("An episode log's own column is found by name, and a missing one is named", "[train][progress]") {
  const TrainEpisodeLog l = SampleLog();
  CHECK(l.Column("critic_loss") == 0.0625);
  CHECK(l.Column("replay_size") == 2000000.0);
  CHECK_THROWS_WITH(l.Column("entropy"), Contains("no column 'entropy'") && Contains("critic_loss, replay_size"));
}

TEST_CASE("The end event has the curriculum's outcome only for a run with a curriculum", "[train][progress]") {
  TrainRunSummary s;
  s.algorithm = "mappo";
  s.episodes = 12;
  s.env_steps = 900;
  s.updates = 6;
  s.seconds = 2.0;
  CHECK(detail::EndEventJson(s).dump() ==
        R"({"env_steps":900,"episode":12,"event":"end","interrupted":false,"seconds":2.0,"updates":6})");
  s.curriculum = true;
  s.finished_curriculum = true;
  s.mastered = {"maze_01"};
  s.interrupted = true;
  CHECK(detail::EndEventJson(s).dump() ==
        R"({"env_steps":900,"episode":12,"event":"end","finished_curriculum":true,"interrupted":true,"mastered":["maze_01"],"seconds":2.0,"updates":6})");
}
