#include <catch2/catch.hpp>

#include "coopnav/task/reward.hpp"

using namespace coopnav;

namespace {
// A corridor along x: sectors 1, 2 (left) and 5, 6 (right) blocked at 1.2 m.
SectorReadings Corridor() {
  SectorReadings s = SectorReadings::Ones();
  s[1] = s[2] = s[5] = s[6] = 0.1f;
  return s;
}
const RewardConfig kC;  // the documented defaults
}  // namespace

TEST_CASE("ProgressReward pays only improvement over the best distance", "[task][reward]") {
  CHECK(ProgressReward(kC, 10.0, 9.8) == Approx(0.2));
  CHECK(ProgressReward(kC, 10.0, 10.3) == 0.0);
  CHECK(DistancePenalty(kC, 10.0) == Approx(-0.05));
}

TEST_CASE("GoalOccluded compares the goal sector's range with the goal distance", "[task][reward]") {
  SectorReadings s = SectorReadings::Ones();
  CHECK_FALSE(GoalOccluded(s, 12.0, {5.0, 0.0, 0.0}));
  s[0] = 0.25f;  // 3 m ahead
  CHECK(GoalOccluded(s, 12.0, {5.0, 0.0, 0.0}));
  CHECK_FALSE(GoalOccluded(s, 12.0, {2.0, 0.0, 0.0}));  // obstacle behind the goal
  CHECK_FALSE(GoalOccluded(s, 12.0, {0.0, 5.0, 0.0}));  // goal in sector 2, which is clear
}

TEST_CASE("CorridorKappa counts opposite blocked pairs only while the goal is occluded", "[task][reward]") {
  const SectorReadings corridor = Corridor();
  // Goal straight down a clear corridor: visible, kappa = 0.
  const bool visible = GoalOccluded(corridor, 12.0, {5.0, 0.0, 0.0});
  CHECK_FALSE(visible);
  CHECK(CorridorKappa(corridor, 0.25, visible) == 0.0);
  // Same corridor, goal behind the wall on the left (sector 2 at 1.2 m < 5 m): pairs (1,5), (2,6).
  const bool hidden = GoalOccluded(corridor, 12.0, {0.0, 5.0, 0.0});
  CHECK(hidden);
  CHECK(CorridorKappa(corridor, 0.25, hidden) == Approx(1.0));
  // One pair -> 0.5; three pairs -> clipped to 1.
  SectorReadings one = SectorReadings::Ones();
  one[2] = one[6] = 0.1f;
  CHECK(CorridorKappa(one, 0.25, true) == Approx(0.5));
  SectorReadings three = Corridor();
  three[3] = three[7] = 0.1f;
  CHECK(CorridorKappa(three, 0.25, true) == Approx(1.0));
  // Blocked on one side only is a wall, not a corridor.
  SectorReadings wall = SectorReadings::Ones();
  wall[0] = wall[1] = wall[2] = wall[3] = 0.1f;
  CHECK(CorridorKappa(wall, 0.25, true) == 0.0);
  // w_p d beta kappa + w_c kappa = 0.005 * 10 * 0.5 * 0.5 + 0.05 * 0.5.
  CHECK(CorridorReward(kC, 10.0, 0.5) == Approx(0.0375));
}

TEST_CASE("Novelty, loop and proximity terms", "[task][reward]") {
  CHECK(NoveltyReward(kC, 0) == Approx(0.05));
  CHECK(NoveltyReward(kC, 3) == Approx(0.025));
  CHECK(LoopPenalty(kC, 0.2, 0.35) == Approx(-0.075));
  CHECK(LoopPenalty(kC, 0.5, 0.35) == 0.0);
  CHECK(ProximityPenalty(kC, 2.0) == 0.0);
  CHECK(ProximityPenalty(kC, 1.0) == Approx(-0.1));         // 0.2 * 0.5
  CHECK(ProximityPenalty(kC, 0.5) == Approx(-0.5));         // 0.2 * 1.0 + 1.0 * 0.3
}

TEST_CASE("GoalAlignment is the cosine to the goal, zero when occluded", "[task][reward]") {
  CHECK(GoalAlignment({1, 0, 0}, {0, 5, 0}, false) == Approx(0.0).margin(1e-12));
  CHECK(GoalAlignment({1, 1, 0}, {3, 0, 0}, false) == Approx(std::sqrt(0.5)));
  CHECK(GoalAlignment({-2, 0, 0}, {3, 0, 0}, false) == Approx(-1.0));
  CHECK(GoalAlignment({1, 0, 0}, {3, 0, 0}, true) == 0.0);
  CHECK(GoalAlignment({0, 0, 0}, {3, 0, 0}, false) == 0.0);
  // w_align alpha + w_prog Delta p alpha = 0.05 + 5 * 0.01.
  CHECK(AlignmentReward(kC, 1.0, 0.01) == Approx(0.1));
  CHECK(AlignmentReward(kC, -1.0, -0.01) == Approx(-0.05 + 0.05));
}

TEST_CASE("Local optima and collision penalties", "[task][reward]") {
  CHECK(LocalOptimaPenalty(kC, true) == -1.0);
  CHECK(LocalOptimaPenalty(kC, false) == 0.0);
  CHECK(CollisionPenalty(kC, {1, 0, 0}) == Approx(-2.0));
  CHECK(CollisionPenalty(kC, {1, 1, 0}) == Approx(-5.0));
  CHECK(CollisionPenalty(kC, {1, 1, 1}) == Approx(-8.0));
  CHECK(CollisionPenalty(kC, {0, 0, 0}) == 0.0);
}

TEST_CASE("ArrivalReward pays each milestone once", "[task][reward]") {
  ArrivalMilestones paid;
  CHECK(ArrivalReward(kC, 6.0, 10.0, 3.0, false, &paid) == 0.0);  // progress 0.4
  CHECK(ArrivalReward(kC, 5.0, 10.0, 3.0, false, &paid) == Approx(2.0));  // progress 0.5
  CHECK(ArrivalReward(kC, 4.9, 10.0, 3.0, false, &paid) == 0.0);
  CHECK(ArrivalReward(kC, 2.9, 10.0, 3.0, false, &paid) == Approx(3.0));  // near goal
  CHECK(ArrivalReward(kC, 1.9, 10.0, 3.0, true, &paid) == Approx(10.0));
  CHECK(ArrivalReward(kC, 1.9, 10.0, 3.0, true, &paid) == 0.0);
  ArrivalMilestones fresh;  // all crossed in one step
  CHECK(ArrivalReward(kC, 1.9, 10.0, 3.0, true, &fresh) == Approx(15.0));
}

TEST_CASE("Team synchronisation and spread for N = 2 and N = 3", "[task][reward]") {
  // N = 2: p = (0.6, 0.2) -> s = 0.2; delta = 4 / d_max.
  CHECK(TeamSyncReward(kC, {4.0, 8.0}, {10.0, 10.0}) == Approx(0.02));
  CHECK(TeamSpreadPenalty(kC, {4.0, 8.0}, 20.0) == Approx(-0.02));
  // N = 3: p = (0.9, 0.5, 0.25) -> s = 0.25; delta = 8 / 20.
  CHECK(TeamSyncReward(kC, {1.0, 5.0, 9.0}, {10.0, 10.0, 12.0}) == Approx(0.025));
  CHECK(TeamSpreadPenalty(kC, {1.0, 5.0, 9.0}, 20.0) == Approx(-0.04));
  // Progress is clipped: an agent farther than at the start counts as 0.
  CHECK(TeamSyncReward(kC, {12.0, 1.0}, {10.0, 10.0}) == 0.0);
  CHECK(ArrivalGapPenalty(kC, 100, 150, 500) == Approx(-0.5));
  CHECK(TeamCollisionPenalty(kC, true) == -1.0);
  TeamMilestones paid;
  CHECK(TeamEventBonus(kC, false, true, false, &paid) == Approx(5.0));
  CHECK(TeamEventBonus(kC, false, true, false, &paid) == 0.0);
  CHECK(TeamEventBonus(kC, true, true, true, &paid) == Approx(22.0));
}

namespace {
AgentRewardInput Agent(double d, bool arrived, int arrival_step) {
  AgentRewardInput a;
  a.distance = d;
  a.to_goal = {d, 0.0, 0.0};
  a.velocity = {1.0, 0.0, 0.0};
  a.arrived = arrived;
  a.arrival_step = arrival_step;
  return a;
}
RewardContext Context() {
  RewardContext ctx;
  ctx.d_max = 20.0;
  ctx.horizon = 500;
  ctx.r_near = 3.0;
  return ctx;
}
}  // namespace

TEST_CASE("RewardTracker pays the arrival gap once, when the last agent arrives (N = 2)", "[task][reward]") {
  RewardTracker tracker(kC, Context());
  tracker.Reset({10.0, 10.0});
  StepRewards r;
  // Step A: agent 0 arrives at step 100; agent 1 halfway (progressive).
  tracker.Compute({Agent(1.9, true, 100), Agent(5.0, false, -1)}, &r);
  CHECK(r.team[static_cast<int>(TeamRewardTerm::kArrivalGap)] == 0.0);
  CHECK(r.team[static_cast<int>(TeamRewardTerm::kEvents)] == Approx(2.0));  // all progressive
  CHECK(r.agent[0][static_cast<int>(RewardTerm::kArrival)] == Approx(15.0));
  // Step B: agent 1 arrives at step 150.
  tracker.Compute({Agent(1.9, true, 100), Agent(1.95, true, 150)}, &r);
  CHECK(r.team[static_cast<int>(TeamRewardTerm::kArrivalGap)] == Approx(-0.5));
  CHECK(r.team[static_cast<int>(TeamRewardTerm::kEvents)] == Approx(25.0));  // all arrived + all near
  CHECK(r.agent_total[0] == 0.0);  // arrived earlier: no individual reward
  CHECK(r.agent[1][static_cast<int>(RewardTerm::kArrival)] == Approx(13.0));  // near + arrival
  CHECK(r.total == Approx(r.team_total + r.agent_total.sum()));
  // Step C: nothing is paid twice.
  tracker.Compute({Agent(1.9, true, 100), Agent(1.95, true, 150)}, &r);
  CHECK(r.team[static_cast<int>(TeamRewardTerm::kArrivalGap)] == 0.0);
  CHECK(r.team[static_cast<int>(TeamRewardTerm::kEvents)] == 0.0);
  CHECK(r.agent_total.sum() == 0.0);
}

TEST_CASE("RewardTracker team terms for N = 3", "[task][reward]") {
  RewardTracker tracker(kC, Context());
  tracker.Reset({10.0, 10.0, 12.0});
  StepRewards r;
  AgentRewardInput a0 = Agent(1.0, false, -1), a1 = Agent(5.0, false, -1), a2 = Agent(9.0, false, -1);
  a2.collided = {0, 1, 0};
  tracker.Compute({a0, a1, a2}, &r);
  CHECK(r.team[static_cast<int>(TeamRewardTerm::kSync)] == Approx(0.025));
  CHECK(r.team[static_cast<int>(TeamRewardTerm::kSpread)] == Approx(-0.04));
  CHECK(r.team[static_cast<int>(TeamRewardTerm::kTeamCollision)] == -1.0);
  CHECK(r.agent[2][static_cast<int>(RewardTerm::kCollision)] == Approx(-3.0));
  // Agent 1: best 10 -> 5, progress 5 m; Delta p = 0.5, alpha = 1 -> 0.05 + 5 * 0.5.
  CHECK(r.agent[1][static_cast<int>(RewardTerm::kProgress)] == Approx(5.0));
  CHECK(r.agent[1][static_cast<int>(RewardTerm::kAlignment)] == Approx(2.55));
  CHECK(r.agent[1][static_cast<int>(RewardTerm::kDistance)] == Approx(-0.025));
  CHECK(r.agent[1][static_cast<int>(RewardTerm::kNovelty)] == Approx(0.05));
  CHECK(r.total == Approx(r.team_total + r.agent_total.sum()));
  // All three arrive at steps 40, 60, 90: gap (90 - 40) / 500 * 5.
  tracker.Compute({Agent(1.0, true, 40), Agent(1.0, true, 60), Agent(1.0, true, 90)}, &r);
  CHECK(r.team[static_cast<int>(TeamRewardTerm::kArrivalGap)] == Approx(-0.5));
}
