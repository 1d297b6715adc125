#include "coopnav/env/config.hpp"

#include "env/config_json.hpp"

namespace coopnav {
namespace detail {

void ReadSimConfig(const JsonView& view, SimConfig* out) {
  FieldReader r(view);
  r.Number("dt", &out->dt, 1e-4, 1.0);
  r.Bool("terminate_on_collision", &out->terminate_on_collision);
  r.Integer("max_steps", &out->max_steps, 0, 1000000);
  r.Number("start_jitter", &out->start_jitter, 0.0, 5.0);
  if (r.Has("uav")) {
    FieldReader u(view["uav"]);
    UavConfig& c = out->uav;
    u.Number("radius", &c.radius, 0.01, 5.0);
    u.Number("v_max_xy", &c.v_max_xy, 0.01, 100.0);
    u.Number("v_max_z", &c.v_max_z, 0.01, 100.0);
    u.Number("tau_v", &c.tau_v, 1e-3, 100.0);
    u.Number("takeoff_z", &c.takeoff_z, 0.0, 1000.0);
    u.Number("r_goal", &c.r_goal, 0.01, 100.0);
    u.Number("r_near", &c.r_near, 0.01, 100.0);
    u.Number("command_sigma", &c.command_sigma, 0.0, 1.0);
    u.Finish();
  }
  if (r.Has("lidar")) {
    FieldReader l(view["lidar"]);
    LidarConfig& c = out->lidar;
    l.Integer("num_rays", &c.num_rays, 8, 100000);
    l.Number("range", &c.range, 0.1, 1000.0);
    l.Number("mount_height", &c.mount_height, -10.0, 10.0);
    l.Integer("num_sectors", &c.num_sectors, 1, 1024);
    l.Number("noise_sigma", &c.noise_sigma, 0.0, 100.0);
    l.Number("dropout", &c.dropout, 0.0, 1.0);
    l.Finish();
  }
  r.Finish();
}

Json SimConfigJson(const SimConfig& c) {
  return {{"dt", c.dt},
          {"terminate_on_collision", c.terminate_on_collision},
          {"max_steps", c.max_steps},
          {"start_jitter", c.start_jitter},
          {"uav",
           {{"radius", c.uav.radius}, {"v_max_xy", c.uav.v_max_xy}, {"v_max_z", c.uav.v_max_z}, {"tau_v", c.uav.tau_v},
            {"takeoff_z", c.uav.takeoff_z}, {"r_goal", c.uav.r_goal}, {"r_near", c.uav.r_near},
            {"command_sigma", c.uav.command_sigma}}},
          {"lidar",
           {{"num_rays", c.lidar.num_rays}, {"range", c.lidar.range}, {"mount_height", c.lidar.mount_height},
            {"num_sectors", c.lidar.num_sectors}, {"noise_sigma", c.lidar.noise_sigma}, {"dropout", c.lidar.dropout}}}};
}

}  // namespace detail

SimConfig ParseSimConfig(const std::string& json_text, const std::string& source) {
  const detail::Json root = detail::ParseJsonStrict(json_text, source);
  SimConfig c;
  detail::ReadSimConfig(detail::JsonView(root, source), &c);
  return c;
}

SimConfig PatchSimConfig(SimConfig base, const std::string& json_text, const std::string& source) {
  const detail::Json root = detail::ParseJsonStrict(json_text, source);
  detail::ReadSimConfig(detail::JsonView(root, source), &base);
  return base;
}

std::string SimConfigToJson(const SimConfig& config) { return detail::SimConfigJson(config).dump(2); }

}  // namespace coopnav
