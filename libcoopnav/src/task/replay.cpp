#include "coopnav/task/replay.hpp"

#include <cmath>
#include <cstdio>
#include <initializer_list>

#include "core/json.hpp"
#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/obs/layout.hpp"
#include "task/replay_page.hpp"

namespace coopnav {
namespace {

using detail::Json;

// Decimals of each kind of number in the page's data.
constexpr int kMetres = 3;       // mm
constexpr int kRanges = 2;       // LiDAR ranges, cm
constexpr int kDecimals = 3;     // readings, omega, gate weights, rewards
constexpr int kAngle = 4;        // radians

// `x` rounded to `decimals` places without trailing zeros ("12", "0.5", "-1.25", "0" for -0.0);
// null when not finite.
void AppendNumber(double x, int decimals, std::string* out) {
  if (!std::isfinite(x)) {
    *out += "null";
    return;
  }
  const double scale = std::pow(10.0, decimals);
  const double r = std::round(x * scale) / scale;
  if (r == 0.0) {
    *out += '0';
    return;
  }
  char buf[48];
  int len = std::snprintf(buf, sizeof buf, "%.*f", decimals, r);
  if (decimals > 0) {
    while (buf[len - 1] == '0') --len;
    if (buf[len - 1] == '.') --len;
  }
  out->append(buf, static_cast<std::size_t>(len));
}

// JSON text that can sit inside a <script> element: "</script" or "<!--" would change how the
// HTML parser reads it. '<' occurs only inside JSON strings, where \u003c is the same character.
std::string ScriptSafe(const std::string& json) {
  std::string out;
  out.reserve(json.size());
  for (char c : json) {
    if (c == '<') out += "\\u003c"; else out += c;
  }
  return out;
}

void AppendString(const std::string& s, std::string* out) {
  // Invalid UTF-8 (a scenario named after a file) becomes U+FFFD instead of throwing.
  *out += ScriptSafe(Json(s).dump(-1, ' ', false, Json::error_handler_t::replace));
}

void AppendKey(const char* key, std::string* out) {
  *out += '"';
  *out += key;
  *out += "\":";
}

void AppendNumbers(std::initializer_list<double> values, int decimals, std::string* out) {
  *out += '[';
  bool first = true;
  for (double v : values) {
    if (!first) *out += ',';
    first = false;
    AppendNumber(v, decimals, out);
  }
  *out += ']';
}

// ,"key":[[...],[...]]: one flat array per frame from `first` on; `row(frame, emit)` calls
// emit(value, decimals) for each number of the frame.
template <typename Fn>
void AppendPerFrame(const char* key, const std::vector<ReplayFrame>& frames, std::size_t first, Fn&& row,
                    std::string* out) {
  *out += ',';
  AppendKey(key, out);
  *out += '[';
  for (std::size_t t = first; t < frames.size(); ++t) {
    if (t > first) *out += ',';
    *out += '[';
    bool first_value = true;
    row(frames[t], [&](double x, int decimals) {
      if (!first_value) *out += ',';
      first_value = false;
      AppendNumber(x, decimals, out);
    });
    *out += ']';
  }
  *out += ']';
}

void AppendScene(const Scenario& s, std::string* out) {
  *out += '{';
  AppendKey("name", out);
  AppendString(s.name, out);
  *out += ',';
  AppendKey("type", out);
  AppendString(ToString(s.type), out);
  *out += ',';
  AppendKey("bounds", out);
  AppendNumbers({s.bounds_min.x(), s.bounds_min.y(), s.bounds_min.z(), s.bounds_max.x(), s.bounds_max.y(), s.bounds_max.z()},
                kMetres, out);
  // [cx, cy, cz, sx, sy, sz, yaw]; the yaw with more decimals, as radians.
  *out += ',';
  AppendKey("boxes", out);
  *out += '[';
  for (std::size_t k = 0; k < s.boxes.size(); ++k) {
    const BoxObstacle& b = s.boxes[k];
    if (k > 0) *out += ',';
    AppendNumbers({b.center.x(), b.center.y(), b.center.z(), b.size.x(), b.size.y(), b.size.z()}, kMetres, out);
    out->back() = ',';  // the yaw joins the array
    AppendNumber(b.yaw, kAngle, out);
    *out += ']';
  }
  *out += "],";
  // [cx, cy, radius, height]; height 0 (to the ceiling) written as the flight volume's height.
  AppendKey("cylinders", out);
  *out += '[';
  for (std::size_t k = 0; k < s.cylinders.size(); ++k) {
    const CylinderObstacle& c = s.cylinders[k];
    if (k > 0) *out += ',';
    AppendNumbers({c.center.x(), c.center.y(), c.radius, c.height > 0.0 ? c.height : s.bounds_max.z() - s.bounds_min.z()},
                  kMetres, out);
  }
  *out += "],";
  // [sx, sy, sz, from x, y, z, to x, y, z]
  AppendKey("moving", out);
  *out += '[';
  for (std::size_t k = 0; k < s.moving.size(); ++k) {
    const MovingObstacle& m = s.moving[k];
    if (k > 0) *out += ',';
    AppendNumbers({m.size.x(), m.size.y(), m.size.z(), m.from.x(), m.from.y(), m.from.z(), m.to.x(), m.to.y(), m.to.z()},
                  kMetres, out);
  }
  *out += "]}";
}

void AppendEpisode(const EpisodeTrace& e, const Replay& replay, std::string* out) {
  const std::vector<ReplayFrame>& f = e.frames;
  COOPNAV_DEMAND(!f.empty());
  *out += '{';
  AppendKey("scene", out);
  *out += std::to_string(e.scene) + ',';
  AppendKey("variant", out);
  AppendString(e.variant, out);
  *out += ',';
  AppendKey("seed", out);
  AppendString(std::to_string(e.seed), out);  // a string: JavaScript numbers hold 53 bits
  *out += ',';
  AppendKey("steps", out);
  *out += std::to_string(e.steps()) + ',';
  AppendKey("agents", out);
  *out += std::to_string(e.goal.size()) + ',';
  AppendKey("goal", out);
  *out += '[';
  for (std::size_t i = 0; i < e.goal.size(); ++i) {
    if (i > 0) *out += ',';
    AppendNumbers({e.goal[i].x(), e.goal[i].y(), e.goal[i].z()}, kMetres, out);
  }
  *out += ']';
  // Frames 0..steps.
  AppendPerFrame("pos", f, 0, [](const ReplayFrame& fr, auto&& emit) {
    for (const Eigen::Vector3d& p : fr.position)
      for (int k = 0; k < 3; ++k) emit(p[k], kMetres);
  }, out);
  AppendPerFrame("mov", f, 0, [](const ReplayFrame& fr, auto&& emit) {
    for (const Eigen::Vector3d& p : fr.moving_center)
      for (int k = 0; k < 3; ++k) emit(p[k], kMetres);
  }, out);
  AppendPerFrame("rays", f, 0, [](const ReplayFrame& fr, auto&& emit) {
    for (Eigen::Index i = 0; i < fr.lidar_ranges.size(); ++i) emit(fr.lidar_ranges.data()[i], kRanges);
  }, out);
  AppendPerFrame("sec", f, 0, [](const ReplayFrame& fr, auto&& emit) {
    for (Eigen::Index i = 0; i < fr.lidar_sectors.size(); ++i) emit(fr.lidar_sectors.data()[i], kDecimals);
  }, out);
  // Steps 1..steps (the frame each step led to).
  AppendPerFrame("ctl", f, 1, [](const ReplayFrame& fr, auto&& emit) {
    for (unsigned c : fr.control) emit(c, 0);
  }, out);
  AppendPerFrame("col", f, 1, [](const ReplayFrame& fr, auto&& emit) {
    for (unsigned c : fr.collisions) emit(c, 0);
  }, out);
  if (replay.safety)
    AppendPerFrame("corr", f, 1, [](const ReplayFrame& fr, auto&& emit) {
      for (double c : fr.safety_correction) emit(c, kDecimals);
    }, out);
  AppendPerFrame("omega", f, 1, [](const ReplayFrame& fr, auto&& emit) {
    for (Eigen::Index i = 0; i < fr.omega.rows(); ++i)
      for (Eigen::Index k = 0; k < fr.omega.cols(); ++k) emit(fr.omega(i, k), kDecimals);
  }, out);
  const Eigen::Index experts = f.size() > 1 ? f[1].gate.cols() : 0;
  *out += ',';
  AppendKey("experts", out);
  *out += std::to_string(experts);
  if (experts > 0)
    AppendPerFrame("gate", f, 1, [](const ReplayFrame& fr, auto&& emit) {
      for (Eigen::Index i = 0; i < fr.gate.rows(); ++i)
        for (Eigen::Index k = 0; k < fr.gate.cols(); ++k) emit(fr.gate(i, k), kDecimals);
    }, out);
  AppendPerFrame("terms", f, 1, [](const ReplayFrame& fr, auto&& emit) {
    for (const RewardBreakdown& b : fr.reward_terms)
      for (double x : b) emit(x, kDecimals);
  }, out);
  AppendPerFrame("team", f, 1, [](const ReplayFrame& fr, auto&& emit) {
    for (double x : fr.team_terms) emit(x, kDecimals);
  }, out);
  *out += ',';
  AppendKey("r", out);
  *out += '[';
  for (std::size_t t = 1; t < f.size(); ++t) {
    if (t > 1) *out += ',';
    AppendNumber(f[t].reward, kDecimals, out);
  }
  *out += "]}";
}

}  // namespace

ReplayRecorder::ReplayRecorder(const ReplayOptions& options) : options_(options) {
  COOPNAV_THROW_UNLESS(options.ray_stride >= 1, "replay: ray_stride must be >= 1, got " << options.ray_stride);
  replay_.ray_stride = options.ray_stride;
}

ReplayFrame ReplayRecorder::StateFrame(const WorldState& s) const {
  ReplayFrame f;
  f.position = s.position;
  f.moving_center = s.moving_center;
  const int n = s.num_agents();
  const int rays = static_cast<int>(s.lidar_ranges.cols());
  const int kept = (rays + options_.ray_stride - 1) / options_.ray_stride;
  f.lidar_ranges.resize(n, kept);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < kept; ++k) f.lidar_ranges(i, k) = s.lidar_ranges(i, k * options_.ray_stride);
  f.lidar_sectors = s.lidar_sectors;
  return f;
}

void ReplayRecorder::BeginEpisode(const NavEnv& env, const std::string& policy, std::uint64_t seed) {
  COOPNAV_THROW_UNLESS(env.started(), "replay: BeginEpisode before NavEnv::Reset");
  const SimConfig& sim = env.sim_config();
  replay_.policy = policy;
  replay_.intervention = env.task_config().intervention.enabled;
  replay_.safety = env.task_config().safety.enabled;
  replay_.dt = sim.dt;
  replay_.uav_radius = sim.uav.radius;
  replay_.r_goal = sim.uav.r_goal;
  replay_.lidar_range = sim.lidar.range;
  replay_.lidar_mount = sim.lidar.mount_height;
  replay_.num_rays = sim.lidar.num_rays;
  replay_.theta = env.task_config().obs.theta;
  const int index = env.current_scenario();
  if (static_cast<int>(scene_of_.size()) <= index) scene_of_.resize(index + 1, -1);
  if (scene_of_[index] < 0) {
    scene_of_[index] = static_cast<int>(replay_.scenes.size());
    replay_.scenes.push_back(env.current_model().scenario());
  }
  EpisodeTrace e;
  e.scene = scene_of_[index];
  e.variant = env.current_model().variants()[env.state().variant].id;
  e.seed = seed;
  e.goal = env.state().goal;
  e.frames.push_back(StateFrame(env.state()));
  replay_.episodes.push_back(std::move(e));
  omega_.resize(0, 0);
  gate_.resize(0, 0);
}

void ReplayRecorder::RecordDecision(const MultiAgentObs& obs, const Eigen::MatrixXd* gate) {
  omega_ = obs.current.middleCols<kObsOmegaSize>(kObsOmegaBegin).cast<double>();
  if (gate) gate_ = *gate; else gate_.resize(obs.num_agents(), 0);
}

void ReplayRecorder::RecordStep(const NavEnv& env, const StepResult& r) {
  COOPNAV_THROW_UNLESS(!replay_.episodes.empty(), "replay: RecordStep before BeginEpisode");
  const StepInfo& info = r.info;
  const int n = env.num_agents();
  ReplayFrame f = StateFrame(env.state());
  f.control.assign(n, 0u);
  f.collisions.assign(n, 0u);
  f.safety_correction.assign(n, 0.0);
  for (int i = 0; i < n; ++i) {
    unsigned c = 0;
    if (info.intervention_active[i]) c |= kReplayOverride;
    if (info.local_optima_triggered[i]) c |= kReplayTriggered;
    if (info.dead_end[i]) c |= kReplayDeadEnd;
    if (info.safety[i].corrected) c |= kReplaySafetyCorrected;
    if (!info.safety[i].feasible) c |= kReplaySafetyInfeasible;
    if (info.arrived[i]) c |= kReplayArrived;
    f.control[i] = c;
    for (int t = 0; t < kNumCollisionTypes; ++t)
      if (info.collisions[i][t]) f.collisions[i] |= 1u << t;
    f.safety_correction[i] = info.safety[i].correction;
  }
  f.omega = omega_.rows() == n ? omega_ : Eigen::MatrixXd::Zero(n, kObsOmegaSize);
  f.gate = gate_.rows() == n ? gate_ : Eigen::MatrixXd(n, 0);
  f.reward_terms = info.reward_terms;
  f.team_terms = info.team_terms;
  f.reward = r.reward;
  replay_.episodes.back().frames.push_back(std::move(f));
}

std::string ReplayJson(const Replay& replay) {
  // The episodes are written as text, not through a nlohmann DOM: the DOM of a 20-episode maze_07
  // evaluation doubled coopnav-eval's peak memory (85 MB against 41 MB).
  std::string out;
  Json head = Json::object();
  head["format"] = "coopnav-replay/1";
  head["policy"] = replay.policy;
  head["intervention"] = replay.intervention;
  head["safety"] = replay.safety;
  head["dt"] = replay.dt;
  head["uav_radius"] = replay.uav_radius;
  head["r_goal"] = replay.r_goal;
  head["lidar"] = {{"range", replay.lidar_range},
                   {"mount", replay.lidar_mount},
                   {"num_rays", replay.num_rays},
                   {"stride", replay.ray_stride},
                   {"theta", replay.theta}};
  Json terms = Json::array();
  for (int k = 0; k < kNumRewardTerms; ++k) terms.push_back(ToString(static_cast<RewardTerm>(k)));
  head["reward_terms"] = terms;
  Json team = Json::array();
  for (int k = 0; k < kNumTeamRewardTerms; ++k) team.push_back(ToString(static_cast<TeamRewardTerm>(k)));
  head["team_terms"] = team;
  out = ScriptSafe(head.dump(-1, ' ', false, Json::error_handler_t::replace));
  out.pop_back();  // the closing brace; scenes and episodes follow
  out += ',';
  AppendKey("scenes", &out);
  out += '[';
  for (std::size_t k = 0; k < replay.scenes.size(); ++k) {
    if (k > 0) out += ',';
    AppendScene(replay.scenes[k], &out);
  }
  out += "],";
  AppendKey("episodes", &out);
  out += '[';
  for (std::size_t k = 0; k < replay.episodes.size(); ++k) {
    if (k > 0) out += ',';
    AppendEpisode(replay.episodes[k], replay, &out);
  }
  out += "]}";
  return out;
}

std::string ReplayHtml(const Replay& replay, const std::string& title) {
  COOPNAV_THROW_UNLESS(!replay.episodes.empty(), "replay: no episode was recorded");
  // Both markers are located in the template before anything is inserted, so inserted text is
  // never searched.
  const std::string& page = detail::ReplayPageTemplate();
  const std::string title_marker = "\"@COOPNAV_REPLAY_TITLE@\"", data_marker = "\"@COOPNAV_REPLAY_DATA@\"";
  const std::size_t title_at = page.find(title_marker), data_at = page.find(data_marker);
  COOPNAV_DEMAND(title_at != std::string::npos && data_at != std::string::npos && title_at < data_at);
  std::string out;
  out.reserve(page.size() + replay.episodes.size() * 4096);
  out.append(page, 0, title_at);
  out += ScriptSafe(Json(title).dump());
  out.append(page, title_at + title_marker.size(), data_at - title_at - title_marker.size());
  out += ReplayJson(replay);  // script-safe as written: every string in it went through ScriptSafe
  out.append(page, data_at + data_marker.size(), std::string::npos);
  return out;
}

void WriteReplayPage(const std::string& path, const Replay& replay, const std::string& title) {
  const std::string page = ReplayHtml(replay, title);
  try {
    WriteFileAtomic(path, page);
  } catch (const Error& e) {
    COOPNAV_THROW("replay page " << path << ": " << e.what());
  }
}

}  // namespace coopnav
