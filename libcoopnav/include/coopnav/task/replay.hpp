// Episode replays: what a rollout records at every step (ReplayRecorder, filled by RunRollouts in
// task/rollout.hpp) and the self-contained HTML page that plays it back in a browser
// (`coopnav-eval --replay`, `coopnav-inspect rollout --replay`; docs/replay.md).
//
//   ReplayRecorder recorder;
//   const RolloutReport report = RunRollouts(&env, scenarios, policy, episodes, seed, -1, &recorder);
//   WriteReplayPage("out.html", recorder.replay(), ReplayTitle(report, seed));
//
// Frame t of an episode is the state after t steps (frame 0: after Reset). Frame t >= 1 also
// holds the step that led to it: who flew each UAV, its collisions, its rewards, and the omega and
// gate weights of the observation the action was chosen from (frame t - 1's).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "coopnav/env/scenario.hpp"
#include "coopnav/env/world.hpp"
#include "coopnav/obs/observation.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/reward.hpp"

namespace coopnav {

// Bits of ReplayFrame::control: who flew the step and what happened to its command.
enum ReplayControl : unsigned {
  kReplayOverride = 1u << 0,          // the escape override flew instead of the policy (S8)
  kReplayTriggered = 1u << 1,         // the local-optima diagnosis triggered at this step
  kReplayDeadEnd = 1u << 2,           // an escape was chosen in dead-end mode
  kReplaySafetyCorrected = 1u << 3,   // the safety filter changed the command
  kReplaySafetyInfeasible = 1u << 4,  // ... and no command met every constraint (safest brake)
  kReplayArrived = 1u << 5,           // arrived (hovering, actions ignored)
};

struct ReplayOptions {
  int ray_stride = 20;  // keep LiDAR ray 0, k, 2k, ... (500 rays -> 25, 14.4 degrees apart); >= 1
};

struct ReplayFrame {
  std::vector<Eigen::Vector3d> position;       // (N) m
  std::vector<Eigen::Vector3d> moving_center;  // (M) m, moving-box centres
  RowMatrixXf lidar_ranges;                    // (N, kept rays) m, every ray_stride-th ray
  RowMatrixXf lidar_sectors;                   // (N, num_sectors) in [0, 1]
  // The step that led here; empty in frame 0.
  std::vector<unsigned> control;          // (N) ReplayControl bits
  std::vector<unsigned> collisions;       // (N) bit t set for an event of CollisionType t
  std::vector<double> safety_correction;  // (N) ||u_filtered - u_proposed||, normalised units
  Eigen::MatrixXd omega;                  // (N, 4) (dead, wall, narrow, open) the action was chosen from
  Eigen::MatrixXd gate;                   // (N, experts); 0 columns for policies without a gate
  std::vector<RewardBreakdown> reward_terms;  // (N) r_i by term
  TeamRewardBreakdown team_terms{};
  double reward = 0.0;                        // r_t = r_team + sum_i r_i
};

struct EpisodeTrace {
  int scene = 0;  // index into Replay::scenes
  std::string variant;
  std::uint64_t seed = 0;
  std::vector<Eigen::Vector3d> goal;  // (N) m
  std::vector<ReplayFrame> frames;    // (steps + 1)
  int steps() const { return static_cast<int>(frames.size()) - 1; }
};

struct Replay {
  std::string policy;
  bool intervention = false;  // the local-optima intervention was on
  bool safety = false;        // the safety filter was on
  double dt = 0.1;            // s per step
  double uav_radius = 0.3;    // m
  double r_goal = 2.0;        // m, arrival radius
  double lidar_range = 12.0;  // m
  double lidar_mount = 0.1;   // m above the UAV centre
  int num_rays = 500;         // of the LiDAR; ray j is at angle 2 pi j / num_rays from +x
  int ray_stride = 20;
  double theta = 0.25;        // normalised reading below which a sector counts as blocked (omega)
  std::vector<Scenario> scenes;  // each scenario flown, once
  std::vector<EpisodeTrace> episodes;
};

// Records the episodes of one NavEnv. RunRollouts calls the three hooks around its own loop.
class ReplayRecorder {
 public:
  explicit ReplayRecorder(const ReplayOptions& options = {});

  // After env.Reset: starts an episode with frame 0.
  void BeginEpisode(const NavEnv& env, const std::string& policy, std::uint64_t seed);
  // After the policy acted on `obs`, before env.Step: keeps its omega and `gate` ((N, experts) or
  // null) for the next frame.
  void RecordDecision(const MultiAgentObs& obs, const Eigen::MatrixXd* gate);
  // After env.Step: appends the frame of the new state with `result`'s step data.
  void RecordStep(const NavEnv& env, const StepResult& result);

  const Replay& replay() const { return replay_; }

 private:
  ReplayFrame StateFrame(const WorldState& state) const;

  ReplayOptions options_;
  Replay replay_;
  std::vector<int> scene_of_;  // NavEnv scenario index -> index into replay_.scenes, -1 if none
  Eigen::MatrixXd omega_, gate_;  // of the last RecordDecision
};

// The replay as JSON (the page's data; docs/replay.md lists the keys). Numbers rounded: metres
// to mm (LiDAR ranges to cm), everything else to 3 decimals. Every "<" in a string is written
// as \u003c, so the text can sit in a <script> element as it is.
std::string ReplayJson(const Replay& replay);
// The page: the HTML template (src/task/replay_page.html) with ReplayJson embedded. `title`
// heads the page.
std::string ReplayHtml(const Replay& replay, const std::string& title);
// Writes ReplayHtml atomically (core/io.hpp); throws coopnav::Error naming `path` on failure.
void WriteReplayPage(const std::string& path, const Replay& replay, const std::string& title);

}  // namespace coopnav
