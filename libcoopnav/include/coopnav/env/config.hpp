// Simulator configuration (S1-S4). Every default is the spec's; data/configs/*.json override
// them through the "sim" section (see ParseSimConfig in world.hpp).
#pragma once

namespace coopnav {

struct UavConfig {
  double radius = 0.3;        // m, collision sphere
  double v_max_xy = 2.0;      // m/s, scale of action components 0 and 1
  double v_max_z = 1.0;       // m/s, scale of action component 2
  double tau_v = 0.3;         // s, first-order velocity lag
  double takeoff_z = 1.8;     // m, altitude at reset (and of goals)
  double r_goal = 2.0;        // m, arrival radius
  double r_near = 3.0;        // m, near-goal radius
  // Evaluation/domain-randomisation noise, 0 = off: standard deviation of the Gaussian noise
  // added to each component of the executed (clipped) command, in normalised units [-1, 1],
  // before the velocity lag; the noisy command is clipped to [-1, 1] again. In [0, 1].
  double command_sigma = 0.0;
};

struct LidarConfig {
  int num_rays = 500;          // rays per revolution (one revolution per step)
  double range = 12.0;         // m
  double mount_height = 0.1;   // m above the UAV centre
  int num_sectors = 8;         // equal angular sectors
  double noise_sigma = 0.0;    // m, Gaussian range noise
  double dropout = 0.0;        // probability a ray returns no hit
};

struct SimConfig {
  double dt = 0.1;                      // s, control step
  UavConfig uav;
  LidarConfig lidar;
  bool terminate_on_collision = false;  // S2: collisions do not end the episode by default
  // Caps every scenario's horizon: episodes end (truncated) after min(max_steps, scenario
  // max_steps) steps; 0 = the scenario's own. The reward's arrival-gap normalisation keeps the
  // scenario's horizon T, so a capped episode is a prefix of the uncapped one.
  int max_steps = 0;
  // m, 0 = off, at most 5: at Reset each UAV's start (x, y) moves by a uniform draw in a disk of
  // this radius (goals stay put); a draw that collides, leaves the bounds or comes within
  // 2 radius + 0.1 m of another UAV's start is redrawn, up to 32 times, then the nominal start is used.
  double start_jitter = 0.0;
};

// The tighter of two step limits where 0 means "no limit".
inline int CappedSteps(int limit, int cap) {
  if (limit <= 0) return cap;
  return cap > 0 && cap < limit ? cap : limit;
}

}  // namespace coopnav

#include <string>

namespace coopnav {

// Parses a JSON object with the fields above ({"dt":..,"uav":{..},"lidar":{..},
// "terminate_on_collision":..,"max_steps":..,"start_jitter":..}); missing fields keep their defaults, unknown keys and
// out-of-range values throw naming `source` and the JSON pointer.
SimConfig ParseSimConfig(const std::string& json_text, const std::string& source);
// The same fields read over `base`: what the text leaves out keeps `base`'s value (e.g. an
// evaluation protocol's noise settings over a trained team's simulator config).
SimConfig PatchSimConfig(SimConfig base, const std::string& json_text, const std::string& source);
std::string SimConfigToJson(const SimConfig& config);

}  // namespace coopnav
