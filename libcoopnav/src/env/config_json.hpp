// The simulator config's field list (core/json_archive.hpp), for every loader that reads or
// writes it ("sim": {...}).
#pragma once

#include "coopnav/env/config.hpp"
#include "core/json_archive.hpp"

namespace coopnav::detail {

template <typename Archive>
void Serialize(Archive* a, UavConfig* c) {
  a->Visit("radius", &c->radius, 0.01, 5.0, "m, collision sphere");
  a->Visit("v_max_xy", &c->v_max_xy, 0.01, 100.0, "m/s, scale of action components 0 and 1");
  a->Visit("v_max_z", &c->v_max_z, 0.01, 100.0, "m/s, scale of action component 2");
  a->Visit("tau_v", &c->tau_v, 1e-3, 100.0, "s, first-order velocity lag");
  a->Visit("takeoff_z", &c->takeoff_z, 0.0, 1000.0, "m, altitude at reset (and of goals)");
  a->Visit("r_goal", &c->r_goal, 0.01, 100.0, "m, arrival radius");
  a->Visit("r_near", &c->r_near, 0.01, 100.0, "m, near-goal radius");
  a->Visit("command_sigma", &c->command_sigma, 0.0, 1.0, "normalised units, Gaussian noise on the executed command");
}

template <typename Archive>
void Serialize(Archive* a, LidarConfig* c) {
  a->Visit("num_rays", &c->num_rays, 8, 100000, "rays per revolution (one revolution per step)");
  a->Visit("range", &c->range, 0.1, 1000.0, "m");
  a->Visit("mount_height", &c->mount_height, -10.0, 10.0, "m above the UAV centre");
  a->Visit("num_sectors", &c->num_sectors, 1, 1024, "equal angular sectors");
  a->Visit("noise_sigma", &c->noise_sigma, 0.0, 100.0, "m, Gaussian range noise");
  a->Visit("dropout", &c->dropout, 0.0, 1.0, "probability a ray returns no hit");
}

template <typename Archive>
void Serialize(Archive* a, SimConfig* c) {
  a->Visit("dt", &c->dt, 1e-4, 1.0, "s, control step");
  a->Visit("terminate_on_collision", &c->terminate_on_collision, "a collision ends the episode (S2: false)");
  a->Visit("max_steps", &c->max_steps, 0, 1000000, "steps, cap of every scenario's horizon; 0 = the scenario's");
  a->Visit("start_jitter", &c->start_jitter, 0.0, 5.0, "m, radius of the random start offset; 0 = off");
  a->VisitSection("uav", &c->uav, "the UAV model");
  a->VisitSection("lidar", &c->lidar, "the LiDAR");
}

}  // namespace coopnav::detail
