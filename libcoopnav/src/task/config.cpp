#include "coopnav/task/config.hpp"

#include "coopnav/core/io.hpp"
#include "task/config_json.hpp"

namespace coopnav {
namespace detail {
namespace {

constexpr double kBig = 1e6;  // generous upper bound for coefficients: catches typos like 1e30

// One list per struct serves both the reader and the writer, so they cannot drift apart.
// NUM(name, lo, hi), INT(name, lo, hi), BOOL(name).
#define COOPNAV_REWARD_FIELDS(NUM, INT, BOOL) \
  NUM(w_d, 0, kBig) NUM(w_p, 0, kBig) NUM(beta, 0, 1) NUM(w_c, 0, kBig) NUM(w_n, 0, kBig) NUM(w_l, 0, kBig) \
  NUM(w_s1, 0, kBig) NUM(tau_1, 0, 100) NUM(w_s2, 0, kBig) NUM(tau_2, 0, 100) NUM(w_align, 0, kBig)       \
  NUM(w_prog, 0, kBig) NUM(w_opt, 0, kBig) NUM(p_static, 0, kBig) NUM(p_agent, 0, kBig)                  \
  NUM(p_dynamic, 0, kBig) NUM(r_progressive, 0, kBig) NUM(progressive_fraction, 0, 1) NUM(r_near, 0, kBig) \
  NUM(r_arrive, 0, kBig) NUM(c_1, 0, kBig) NUM(c_2, 0, kBig) NUM(c_3, 0, kBig) NUM(b_all_arrived, 0, kBig) \
  NUM(b_all_near, 0, kBig) NUM(b_all_progressive, 0, kBig) NUM(b_team_collision, 0, kBig) NUM(w_safe, 0, kBig) \
  BOOL(vertical_proximity)

#define COOPNAV_INTERVENTION_FIELDS(NUM, INT, BOOL)                                                        \
  BOOL(enabled) NUM(hover_span, 0, 100) NUM(block_distance, 0, 1000) NUM(min_progress, -10, 10)           \
  NUM(block_reading, 0, 1) NUM(wander_distance, 0, 1000) NUM(wander_span, 0, 1000) NUM(goal_margin, 0, 100) \
  INT(duration, 1, 10000) INT(cooldown, 0, 10000) INT(num_candidates, 1, 360) NUM(probe_near, 0, 100)       \
  NUM(probe_far, 0, 100) NUM(probe_step, 0.01, 100) NUM(probe_radius, 0, 100) NUM(half_width, 0, 100) NUM(contact_half_width, 0, 100) NUM(w_novelty, 0, kBig) \
  NUM(w_clearance, 0, kBig) NUM(w_penalty, 0, kBig) NUM(dead_end_clearance, 0, 100) INT(dead_end_count, 0, 360) \
  NUM(dead_w_novelty, 0, kBig) NUM(dead_w_clearance, 0, kBig) NUM(dead_w_penalty, 0, kBig)                  \
  NUM(replan_clearance, 0, 100) NUM(clearance_horizon, 0.01, 1000) INT(max_level, 1, 1000)                  \
  NUM(escalation_progress, 0, 1000) BOOL(release_on_goal_visible) INT(min_override, 0, 10000) BOOL(hold_until_goal_visible) INT(max_override, 1, 100000)              \
  BOOL(rescore_each_step) NUM(switch_margin, 0, kBig) NUM(speed, 0, 1) NUM(altitude_gain, 0, 100) NUM(motion_decay, 0, 1) NUM(goal_regress, 0, kBig) \
  BOOL(stall) BOOL(sight_beyond_range) BOOL(openings) NUM(opening_depth, 0.01, 1000) NUM(opening_half_width, 0, 100) NUM(approach_clearance, 0, 1000) \
  NUM(plan_cell, 0, 100) NUM(plan_clearance, 0, 100) NUM(plan_margin, 0, 100) NUM(plan_lookahead, 0, 100) INT(plan_every, 1, 100000) \
  BOOL(plan_skip_teammates) BOOL(graded_release)

#define COOPNAV_SAFETY_FIELDS(NUM, INT, BOOL)                                                               \
  BOOL(enabled) NUM(gamma, 1e-6, 1) NUM(margin, 0, 10) INT(neighbourhood, 1, 1000) NUM(jump, 0, 100) BOOL(agents) \
  BOOL(vertical) NUM(max_obstacle_speed, 0, 100) NUM(min_obstacle_speed, 0, 100)

#define COOPNAV_MEMORY_FIELDS(NUM, INT, BOOL) \
  NUM(cell, 0.01, 100) INT(window, 2, 100000) NUM(span_scale, 0.01, 1000) NUM(rho_target, 0, 1)

#define COOPNAV_READ_NUM(name, lo, hi) r.Number(#name, &out->name, lo, hi);
#define COOPNAV_READ_INT(name, lo, hi) r.Integer(#name, &out->name, lo, hi);
#define COOPNAV_READ_BOOL(name) r.Bool(#name, &out->name);
#define COOPNAV_WRITE_NUM(name, lo, hi) j[#name] = c.name;
#define COOPNAV_WRITE_INT(name, lo, hi) j[#name] = c.name;
#define COOPNAV_WRITE_BOOL(name) j[#name] = c.name;

void ReadMemoryConfig(const JsonView& view, MemoryConfig* out) {
  FieldReader r(view);
  COOPNAV_MEMORY_FIELDS(COOPNAV_READ_NUM, COOPNAV_READ_INT, COOPNAV_READ_BOOL)
  r.Finish();
}

Json MemoryConfigJson(const MemoryConfig& c) {
  Json j = Json::object();
  COOPNAV_MEMORY_FIELDS(COOPNAV_WRITE_NUM, COOPNAV_WRITE_INT, COOPNAV_WRITE_BOOL)
  return j;
}

}  // namespace

void ReadObsConfig(const JsonView& view, ObsConfig* out) {
  FieldReader r(view);
  r.Number("theta", &out->theta, 0.0, 1.0);
  r.Integer("history", &out->history, 1, 1024);
  r.Bool("goal_z_by_height", &out->goal_z_by_height);
  r.Number("lidar_log_r0", &out->lidar_log_r0, 0.0, 1000.0);
  r.Number("passage_half_width", &out->passage_half_width, 0.0, 100.0);
  if (r.Has("memory")) ReadMemoryConfig(view["memory"], &out->memory);
  r.Finish();
}

void ReadRewardConfig(const JsonView& view, RewardConfig* out) {
  FieldReader r(view);
  COOPNAV_REWARD_FIELDS(COOPNAV_READ_NUM, COOPNAV_READ_INT, COOPNAV_READ_BOOL)
  r.Finish();
  if (out->tau_2 > out->tau_1) view["tau_2"].Fail("expected tau_2 <= tau_1, got " + std::to_string(out->tau_2));
}

void ReadInterventionConfig(const JsonView& view, InterventionConfig* out) {
  FieldReader r(view);
  COOPNAV_INTERVENTION_FIELDS(COOPNAV_READ_NUM, COOPNAV_READ_INT, COOPNAV_READ_BOOL)
  r.Finish();
  if (out->probe_far < out->probe_near)
    view["probe_far"].Fail("expected probe_far >= probe_near, got " + std::to_string(out->probe_far));
  if (out->dead_end_count > out->num_candidates)
    view["dead_end_count"].Fail("expected dead_end_count <= num_candidates, got " +
                                std::to_string(out->dead_end_count));
  if (out->plan_cell > 0.0 && out->plan_cell < 0.05)
    view["plan_cell"].Fail("expected 0 (off) or at least 0.05 m, got " + std::to_string(out->plan_cell));
  if (out->plan_cell > 0.0) {
    // The cost field brushes a disc of plan_margin around every occupied cell at each plan.
    if (out->plan_margin > 64.0 * out->plan_cell)
      view["plan_margin"].Fail("expected at most 64 plan_cell (" + std::to_string(64.0 * out->plan_cell) +
                               " m), got " + std::to_string(out->plan_margin));
    if (out->plan_margin < out->plan_clearance)
      view["plan_margin"].Fail("expected plan_margin >= plan_clearance (" + std::to_string(out->plan_clearance) +
                               " m), got " + std::to_string(out->plan_margin));
  }
}

void ReadSafetyConfig(const JsonView& view, SafetyConfig* out) {
  FieldReader r(view);
  COOPNAV_SAFETY_FIELDS(COOPNAV_READ_NUM, COOPNAV_READ_INT, COOPNAV_READ_BOOL)
  if (r.Has("moving")) {
    const std::string m = view["moving"].StringOneOf({"off", "scan", "truth"});
    out->moving = m == "off" ? MovingEstimate::kOff : m == "scan" ? MovingEstimate::kScan : MovingEstimate::kTruth;
  }
  if (r.Has("replay_action"))
    out->replay_action = view["replay_action"].StringOneOf({"proposed", "executed"}) == "executed"
                             ? ReplayAction::kExecuted
                             : ReplayAction::kProposed;
  r.Finish();
}

Json SafetyConfigJson(const SafetyConfig& c) {
  Json j = Json::object();
  COOPNAV_SAFETY_FIELDS(COOPNAV_WRITE_NUM, COOPNAV_WRITE_INT, COOPNAV_WRITE_BOOL)
  j["moving"] = ToString(c.moving);
  j["replay_action"] = ToString(c.replay_action);
  return j;
}

void ReadTaskConfig(const JsonView& view, TaskConfig* out) {
  FieldReader r(view);
  if (r.Has("obs")) ReadObsConfig(view["obs"], &out->obs);
  if (r.Has("reward")) ReadRewardConfig(view["reward"], &out->reward);
  if (r.Has("intervention")) ReadInterventionConfig(view["intervention"], &out->intervention);
  if (r.Has("safety")) ReadSafetyConfig(view["safety"], &out->safety);
  r.Finish();
}

Json ObsConfigJson(const ObsConfig& c) {
  Json j = Json::object();
  j["theta"] = c.theta;
  j["history"] = c.history;
  j["goal_z_by_height"] = c.goal_z_by_height;
  j["lidar_log_r0"] = c.lidar_log_r0;
  j["passage_half_width"] = c.passage_half_width;
  j["memory"] = MemoryConfigJson(c.memory);
  return j;
}

Json RewardConfigJson(const RewardConfig& c) {
  Json j = Json::object();
  COOPNAV_REWARD_FIELDS(COOPNAV_WRITE_NUM, COOPNAV_WRITE_INT, COOPNAV_WRITE_BOOL)
  return j;
}

Json InterventionConfigJson(const InterventionConfig& c) {
  Json j = Json::object();
  COOPNAV_INTERVENTION_FIELDS(COOPNAV_WRITE_NUM, COOPNAV_WRITE_INT, COOPNAV_WRITE_BOOL)
  return j;
}

}  // namespace detail

namespace {
template <typename T, typename Reader>
T ParseSection(const std::string& text, const std::string& source, Reader read) {
  const detail::Json json = detail::ParseJsonStrict(text, source);
  T out;
  read(detail::JsonView(json, source), &out);
  return out;
}
}  // namespace

TaskConfig ParseTaskConfig(const std::string& text, const std::string& source) {
  return ParseSection<TaskConfig>(text, source, detail::ReadTaskConfig);
}
TaskConfig LoadTaskConfig(const std::string& path) { return ParseTaskConfig(ReadFile(path), path); }
TaskConfig PatchTaskConfig(TaskConfig base, const std::string& text, const std::string& source) {
  const detail::Json json = detail::ParseJsonStrict(text, source);
  detail::ReadTaskConfig(detail::JsonView(json, source), &base);
  return base;
}
ObsConfig ParseObsConfig(const std::string& text, const std::string& source) {
  return ParseSection<ObsConfig>(text, source, detail::ReadObsConfig);
}
RewardConfig ParseRewardConfig(const std::string& text, const std::string& source) {
  return ParseSection<RewardConfig>(text, source, detail::ReadRewardConfig);
}
InterventionConfig ParseInterventionConfig(const std::string& text, const std::string& source) {
  return ParseSection<InterventionConfig>(text, source, detail::ReadInterventionConfig);
}
SafetyConfig ParseSafetyConfig(const std::string& text, const std::string& source) {
  return ParseSection<SafetyConfig>(text, source, detail::ReadSafetyConfig);
}

std::string TaskConfigToJson(const TaskConfig& config) {
  detail::Json j = detail::Json::object();
  j["obs"] = detail::ObsConfigJson(config.obs);
  j["reward"] = detail::RewardConfigJson(config.reward);
  j["intervention"] = detail::InterventionConfigJson(config.intervention);
  j["safety"] = detail::SafetyConfigJson(config.safety);
  return j.dump(2) + "\n";
}

}  // namespace coopnav
