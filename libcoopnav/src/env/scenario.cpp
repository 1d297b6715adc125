#include "coopnav/env/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/env/config.hpp"
#include "coopnav/env/generator.hpp"
#include "coopnav/env/planning.hpp"
#include "core/json.hpp"
#include "env/builtin_scenarios.hpp"
#include "env/geometry2d.hpp"
#include "env/scenario_json.hpp"

namespace coopnav {
namespace {

using detail::JsonView;

constexpr double kPi = 3.14159265358979323846;

// StringOneOf gives the message with the file and JSON pointer; ParseScenarioType maps the name.
ScenarioType ParseType(const JsonView& v) {
  return ParseScenarioType(v.StringOneOf({"basic", "local_optima", "dynamic", "test"}));
}

// A number as a message shows it: shortest of the usual forms ("0.6", "1e+308").
std::string Text(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

std::string Text(const Eigen::Vector3d& p) { return "(" + Text(p.x()) + ", " + Text(p.y()) + ", " + Text(p.z()) + ")"; }

// The extent limit holds for every number of a scenario, not only for the bounds: coordinates
// (bounds corners, obstacle centres and ends, moving-obstacle ends, starts and goals) within
// [-L, L] and sizes (edges, thickness, height, radius) within (0, L], L = max_extent_m. A finite
// but huge value (a box centred at 1e308, a wall whose length overflows to infinity, a 1e200 m
// tall wall) would otherwise reach FCL, the ray caster and the occupancy grid (issue 21).
class ExtentReader {
 public:
  explicit ExtentReader(double limit) : limit_(limit) {}

  double Coordinate(const JsonView& v) const {
    const double x = v.Number();
    if (!(std::abs(x) <= limit_)) v.Fail("expected a coordinate in [-" + Text(limit_) + ", " + Text(limit_) +
                                         "] m (the extent limit), got " + v.json().dump());
    return x;
  }
  Eigen::Vector2d Point2(const JsonView& v) const {
    v.Vector2();  // the shape ("expected 2 numbers") before the values
    return {Coordinate(v[0]), Coordinate(v[1])};
  }
  Eigen::Vector3d Point3(const JsonView& v) const {
    v.Vector3();
    return {Coordinate(v[0]), Coordinate(v[1]), Coordinate(v[2])};
  }
  // A positive length of at most the limit.
  double Length(const JsonView& v) const {
    const double x = v.PositiveNumber();
    if (!(x <= limit_)) TooLong(v);
    return x;
  }
  // Three positive lengths (a box's full edges) of at most the limit.
  Eigen::Vector3d Size3(const JsonView& v) const {
    const Eigen::Vector3d x = v.Vector3();
    if (!(x.array() > 0).all()) v.Fail("expected 3 positive numbers");
    for (int k = 0; k < 3; ++k)
      if (!(x[k] <= limit_)) TooLong(v[static_cast<std::size_t>(k)]);
    return x;
  }

 private:
  [[noreturn]] void TooLong(const JsonView& v) const {
    v.Fail("expected a length in (0, " + Text(limit_) + "] m (the extent limit), got " + v.json().dump());
  }
  double limit_;
};

BoxObstacle ParseBox(const JsonView& v, const ExtentReader& e) {
  v.ExpectOnlyKeys({"center", "size", "yaw"});
  BoxObstacle b;
  b.center = e.Point3(v["center"]);
  b.size = e.Size3(v["size"]);
  if (v.Has("yaw")) b.yaw = v["yaw"].NumberIn(-2 * kPi, 2 * kPi);
  return b;
}

// A wall is a box from (x0, y0) to (x1, y1) standing on the floor; by default it reaches the
// ceiling (S3), so its height is the bounds' z extent.
BoxObstacle ParseWall(const JsonView& v, const Scenario& s, const ExtentReader& e) {
  v.ExpectOnlyKeys({"from", "to", "thickness", "height"});
  const Eigen::Vector2d a = e.Point2(v["from"]);
  const Eigen::Vector2d b = e.Point2(v["to"]);
  const double length = (b - a).norm();
  if (!(length > 1e-6)) v.Fail("wall endpoints \"from\" and \"to\" coincide");
  double thickness = 0.2;
  if (v.Has("thickness")) thickness = e.Length(v["thickness"]);
  const double floor = s.bounds_min.z(), ceiling = s.bounds_max.z();
  double height = ceiling - floor;
  if (v.Has("height")) height = e.Length(v["height"]);
  BoxObstacle box;
  const Eigen::Vector2d mid = 0.5 * (a + b);
  box.center = Eigen::Vector3d(mid.x(), mid.y(), floor + 0.5 * height);
  // The wall's ends are capped by half the thickness so that walls meeting at a corner close it.
  box.size = Eigen::Vector3d(length + thickness, thickness, height);
  box.yaw = std::atan2(b.y() - a.y(), b.x() - a.x());
  return box;
}

CylinderObstacle ParseCylinder(const JsonView& v, const ExtentReader& e) {
  v.ExpectOnlyKeys({"center", "radius", "height"});
  CylinderObstacle c;
  c.center = e.Point2(v["center"]);
  c.radius = e.Length(v["radius"]);
  if (v.Has("height")) c.height = e.Length(v["height"]);
  return c;
}

MovingObstacle ParseMoving(const JsonView& v, const Scenario& s, const ExtentReader& e) {
  v.ExpectOnlyKeys({"size", "from", "to", "speed"});
  MovingObstacle m;
  m.size = e.Size3(v["size"]);
  m.from = e.Point3(v["from"]);
  m.to = e.Point3(v["to"]);
  if (v.Has("speed")) m.speed = v["speed"].NumberIn(1e-3, 100.0);
  if (!((m.to - m.from).norm() > 1e-6)) v["to"].Fail("moving obstacle segment has zero length");
  // The centre's segment stays in the flight volume (the bounds are convex: both ends suffice).
  for (const char* end : {"from", "to"}) {
    const Eigen::Vector3d& c = end[0] == 'f' ? m.from : m.to;
    if ((c.array() < s.bounds_min.array()).any() || (c.array() > s.bounds_max.array()).any()) {
      v[end].Fail("moving obstacle centre " + Text(c) + " is outside the bounds " + Text(s.bounds_min) + " - " +
                  Text(s.bounds_max));
    }
  }
  return m;
}

std::vector<Eigen::Vector2d> ParsePoints(const JsonView& v, int expected_count, const ExtentReader& e) {
  v.ExpectArray();
  if (expected_count >= 0 && static_cast<int>(v.Size()) != expected_count) {
    v.Fail("expected " + std::to_string(expected_count) + " points (one per agent), got " + std::to_string(v.Size()));
  }
  std::vector<Eigen::Vector2d> out;
  for (std::size_t i = 0; i < v.Size(); ++i) out.push_back(e.Point2(v[i]));
  return out;
}

void CheckInside(const Scenario& s, const Eigen::Vector2d& p, double margin, const JsonView& where) {
  if (p.x() - margin < s.bounds_min.x() || p.x() + margin > s.bounds_max.x() || p.y() - margin < s.bounds_min.y() ||
      p.y() + margin > s.bounds_max.y()) {
    where.Fail("point (" + std::to_string(p.x()) + ", " + std::to_string(p.y()) + ") is outside the bounds");
  }
}

// Checks of points against a moving obstacle's sweep. The volume its box grown by the radius on
// every side sweeps contains every point within the radius of the sweep; whether a point is in
// it is whether the phases t in [0, 1] where it is inside the grown box, one interval per axis,
// overlap: a few divisions. Only points in it, near the sweep's edges, need SweptDistance.
class Sweep {
 public:
  Sweep(const MovingObstacle& m, double radius) : m_(&m), grown_(0.5 * m.size + Eigen::Vector3d::Constant(radius)) {}
  const MovingObstacle& obstacle() const { return *m_; }

  // `exact_checks` counts the SweptDistance calls (the validation's budget).
  bool Touches(const Eigen::Vector3d& p, double radius, long* exact_checks) const {
    // p - centre(t) = a + b t; inside the grown box where |a_k + b_k t| <= grown_k for every k.
    const Eigen::Vector3d a = p - m_->from, b = m_->from - m_->to;
    double lo = 0, hi = 1;
    for (int k = 0; k < 3 && lo <= hi; ++k) {
      if (b[k] == 0) {
        if (std::abs(a[k]) > grown_[k]) return false;
        continue;
      }
      double t0 = (-grown_[k] - a[k]) / b[k], t1 = (grown_[k] - a[k]) / b[k];
      if (t0 > t1) std::swap(t0, t1);
      lo = std::max(lo, t0);
      hi = std::min(hi, t1);
    }
    if (lo > hi) return false;
    ++*exact_checks;
    return SweptDistance(*m_, p) <= radius;
  }

 private:
  const MovingObstacle* m_;
  Eigen::Vector3d grown_;  // half edges + radius
};

// Starts an episode can make sense from (issue 21): agent a does not start within the arrival
// radius of its goal (it would have arrived without flying), touching an earlier agent (two UAV
// radii; the agent-agent collision test), or inside the volume a moving obstacle sweeps at
// take-off altitude. The same for goals, where the reversed variants start.
void CheckEpisodeStart(const Scenario& s, const StartGoalPair& pair, int a, const JsonView& start_view,
                       const JsonView& goal_view, double uav_radius, const std::vector<Sweep>& sweeps,
                       long max_exact_checks, long* exact_checks) {
  const UavConfig uav;
  const double gap = (pair.starts[a] - pair.goals[a]).norm();
  if (gap < uav.r_goal) {
    start_view.Fail("start is " + Text(gap) + " m from its goal, within the arrival radius of " + Text(uav.r_goal) +
                    " m: the agent would arrive without flying");
  }
  const double touch = 2.0 * uav_radius;
  for (int b = 0; b < a; ++b) {
    const double d = (pair.starts[a] - pair.starts[b]).norm();
    if (d <= touch) {
      start_view.Fail("start is " + Text(d) + " m from agent " + std::to_string(b) + "'s start: two UAVs of radius " +
                      Text(uav_radius) + " m touch within " + Text(touch) + " m");
    }
    const double g = (pair.goals[a] - pair.goals[b]).norm();
    if (g <= touch) {
      goal_view.Fail("goal is " + Text(g) + " m from agent " + std::to_string(b) + "'s goal: two UAVs of radius " +
                     Text(uav_radius) + " m touch within " + Text(touch) + " m (the reversed variants start there)");
    }
  }
  const Eigen::Vector3d start(pair.starts[a].x(), pair.starts[a].y(), uav.takeoff_z);
  const Eigen::Vector3d goal(pair.goals[a].x(), pair.goals[a].y(), uav.takeoff_z);
  for (std::size_t m = 0; m < sweeps.size(); ++m) {
    auto which = [&] {
      return "moving obstacle " + std::to_string(m) + " (/moving_obstacles/" + std::to_string(m) + ", from " +
             Text(sweeps[m].obstacle().from) + " to " + Text(sweeps[m].obstacle().to) + ")";
    };
    if (sweeps[m].Touches(start, uav_radius, exact_checks)) start_view.Fail("start is in the volume swept by " + which());
    if (sweeps[m].Touches(goal, uav_radius, exact_checks)) goal_view.Fail("goal is in the volume swept by " + which());
  }
  if (*exact_checks > max_exact_checks) {
    start_view.Fail("too large to validate: more than " + std::to_string(max_exact_checks) +
                    " exact distances between starts or goals and the sweeps of moving obstacles (points crowded at "
                    "the edges of many sweeps)");
  }
}

}  // namespace

const char* ToString(ScenarioType type) {
  switch (type) {
    case ScenarioType::kBasic: return "basic";
    case ScenarioType::kLocalOptima: return "local_optima";
    case ScenarioType::kDynamic: return "dynamic";
    case ScenarioType::kTest: return "test";
  }
  return "?";
}

std::vector<PairVariant> Scenario::Variants() const {
  std::vector<PairVariant> out;
  const char* suffix[4] = {"fwd", "rev", "swap", "rev+swap"};
  for (std::size_t b = 0; b < pairs.size(); ++b) {
    const StartGoalPair& base = pairs[b];
    const int n = static_cast<int>(base.starts.size());
    for (int v = 0; v < 4; ++v) {
      PairVariant pv;
      pv.id = base.id + "/" + suffix[v];
      pv.base_index = static_cast<int>(b);
      pv.reversed = (v == 1 || v == 3);
      pv.swapped = (v == 2 || v == 3);
      for (int i = 0; i < n; ++i) {
        // Swapping exchanges the agents' roles: agent i flies agent (n-1-i)'s route.
        const int src = pv.swapped ? n - 1 - i : i;
        pv.starts.push_back(pv.reversed ? base.goals[src] : base.starts[src]);
        pv.goals.push_back(pv.reversed ? base.starts[src] : base.goals[src]);
      }
      out.push_back(std::move(pv));
    }
  }
  return out;
}

Scenario ParseScenario(const std::string& json_text, const std::string& source, double uav_radius,
                       const ScenarioLimits& limits) {
  const detail::Json doc = detail::ParseJsonStrict(json_text, source);
  const JsonView root(doc, source);
  root.ExpectOnlyKeys({"name", "type", "description", "bounds", "max_steps", "curriculum", "obstacles",
                       "moving_obstacles", "pairs"});
  Scenario s;
  s.source = source;
  s.name = root["name"].String();
  if (s.name.empty()) root["name"].Fail("expected a non-empty name");
  if (root.Has("description")) root["description"].String();
  s.type = ParseType(root["type"]);

  const JsonView bounds = root["bounds"];
  bounds.ExpectOnlyKeys({"min", "max"});
  const ExtentReader extent_reader(limits.max_extent_m);
  s.bounds_min = extent_reader.Point3(bounds["min"]);
  s.bounds_max = extent_reader.Point3(bounds["max"]);
  const Eigen::Vector3d extent = s.bounds_max - s.bounds_min;
  if (!(extent.array() > 0).all()) bounds["max"].Fail("expected max > min in every axis");
  if (extent.maxCoeff() > limits.max_extent_m) {
    bounds["max"].Fail("extent larger than the limit of " + std::to_string(limits.max_extent_m) + " m");
  }
  const UavConfig uav;
  if (s.bounds_min.z() + uav_radius >= uav.takeoff_z || s.bounds_max.z() - uav_radius <= uav.takeoff_z) {
    bounds.Fail("the take-off altitude " + std::to_string(uav.takeoff_z) + " m must lie inside the bounds' z range with room for the UAV");
  }

  if (root.Has("max_steps")) s.max_steps = static_cast<int>(root["max_steps"].IntegerIn(1, 1000000));
  if (root.Has("curriculum")) {
    const JsonView c = root["curriculum"];
    c.ExpectOnlyKeys({"tau_eta", "tau_xi"});
    if (c.Has("tau_eta")) s.tau_eta = c["tau_eta"].NumberIn(0, 1);
    if (c.Has("tau_xi")) s.tau_xi = c["tau_xi"].NumberIn(0, 1);
  }

  if (root.Has("obstacles")) {
    const JsonView obs = root["obstacles"];
    obs.ExpectArray();
    if (static_cast<int>(obs.Size()) > limits.max_obstacles) {
      obs.Fail("more than " + std::to_string(limits.max_obstacles) + " obstacles");
    }
    for (std::size_t i = 0; i < obs.Size(); ++i) {
      const JsonView o = obs[i];
      o.ExpectObject();
      if (o.json().size() != 1) o.Fail("expected exactly one of \"box\", \"wall\", \"cylinder\"");
      if (o.Has("box")) s.boxes.push_back(ParseBox(o["box"], extent_reader));
      else if (o.Has("wall")) s.boxes.push_back(ParseWall(o["wall"], s, extent_reader));
      else if (o.Has("cylinder")) s.cylinders.push_back(ParseCylinder(o["cylinder"], extent_reader));
      else o.ExpectOnlyKeys({"box", "wall", "cylinder"});
    }
  }
  if (root.Has("moving_obstacles")) {
    const JsonView mov = root["moving_obstacles"];
    mov.ExpectArray();
    if (static_cast<int>(mov.Size()) > limits.max_obstacles) {
      mov.Fail("more than " + std::to_string(limits.max_obstacles) + " moving obstacles");
    }
    for (std::size_t i = 0; i < mov.Size(); ++i) s.moving.push_back(ParseMoving(mov[i], s, extent_reader));
  }

  const JsonView pairs = root["pairs"];
  pairs.ExpectArray();
  if (pairs.Size() == 0) pairs.Fail("expected at least one start-goal pair");
  if (static_cast<int>(pairs.Size()) > limits.max_pairs) pairs.Fail("more than " + std::to_string(limits.max_pairs) + " pairs");
  int num_agents = -1;
  for (std::size_t i = 0; i < pairs.Size(); ++i) {
    const JsonView p = pairs[i];
    p.ExpectOnlyKeys({"id", "starts", "goals"});
    StartGoalPair pair;
    pair.id = p.Has("id") ? p["id"].String() : "p" + std::to_string(i + 1);
    if (pair.id.empty() || pair.id.find('/') != std::string::npos) p["id"].Fail("expected a non-empty id without '/'");
    for (const auto& other : s.pairs)
      if (other.id == pair.id) p["id"].Fail("duplicate pair id \"" + pair.id + "\"");
    if (num_agents < 0) {
      const JsonView st = p["starts"];
      st.ExpectArray();
      if (st.Size() == 0) st.Fail("expected at least one agent");
      if (static_cast<int>(st.Size()) > limits.max_agents) st.Fail("more than " + std::to_string(limits.max_agents) + " agents");
      num_agents = static_cast<int>(st.Size());
    }
    pair.starts = ParsePoints(p["starts"], num_agents, extent_reader);
    pair.goals = ParsePoints(p["goals"], num_agents, extent_reader);
    s.pairs.push_back(std::move(pair));
  }

  // Geometry: every start and goal inside the bounds and collision-free at take-off altitude,
  // and an A* path for every agent of every pair (obstacles inflated by the UAV radius). The
  // points first: they cost (points x obstacles), the grid (cells + obstacle footprints) after.
  const detail::CrossSection scene(s, uav.takeoff_z);
  std::vector<Sweep> sweeps;
  for (const MovingObstacle& m : s.moving) sweeps.emplace_back(m, uav_radius);
  long exact_sweep_checks = 0;
  for (std::size_t i = 0; i < s.pairs.size(); ++i) {
    const StartGoalPair& pair = s.pairs[i];
    for (int a = 0; a < num_agents; ++a) {
      const JsonView ps = pairs[i]["starts"][a], pg = pairs[i]["goals"][a];
      CheckInside(s, pair.starts[a], uav_radius, ps);
      CheckInside(s, pair.goals[a], uav_radius, pg);
      if (scene.Distance(pair.starts[a]) <= uav_radius) ps.Fail("start is inside or touching an obstacle");
      if (scene.Distance(pair.goals[a]) <= uav_radius) pg.Fail("goal is inside or touching an obstacle");
      CheckEpisodeStart(s, pair, a, ps, pg, uav_radius, sweeps, limits.max_sweep_checks, &exact_sweep_checks);
    }
  }
  // Whether A* finds a path is whether start and goal share a component of the free grid cells.
  const OccupancyGrid grid(s, uav.takeoff_z, uav_radius);
  const FreeSpace free_space(grid);
  for (std::size_t i = 0; i < s.pairs.size(); ++i) {
    for (int a = 0; a < num_agents; ++a) {
      if (!free_space.Connected(s.pairs[i].starts[a], s.pairs[i].goals[a])) {
        pairs[i].Fail("no A* path from start to goal for agent " + std::to_string(a));
      }
    }
  }
  return s;
}

std::vector<std::string> BuiltinScenarioNames() {
  std::vector<std::string> names;
  for (const auto& b : detail::BuiltinScenarios()) names.emplace_back(b.name);
  return names;
}

bool IsBuiltinScenario(const std::string& name) {
  for (const auto& b : detail::BuiltinScenarios())
    if (name == b.name) return true;
  return false;
}

std::string BuiltinScenarioJson(const std::string& name) {
  for (const auto& b : detail::BuiltinScenarios())
    if (name == b.name) return b.json;
  COOPNAV_THROW("unknown built-in scenario \"" << name << "\"");
}

namespace {

constexpr const char* kGeneratedPrefix = "generated:";

// "generated:<type>:<rest>" -> (type, rest); false for any other name.
bool SplitGeneratedName(const std::string& name, ScenarioType* type, std::string* rest) {
  const std::string prefix = kGeneratedPrefix;
  if (name.compare(0, prefix.size(), prefix) != 0) return false;
  const std::size_t colon = name.find(':', prefix.size());
  COOPNAV_THROW_UNLESS(colon != std::string::npos,
                       "scenario \"" << name << "\": expected generated:<type>:<seed> or generated:<type>:<a>-<b>");
  *type = ParseScenarioType(name.substr(prefix.size(), colon - prefix.size()));
  *rest = name.substr(colon + 1);
  return true;
}

// A decimal seed: digits only, < 2^63.
std::uint64_t ParseSeed(const std::string& text, const std::string& name) {
  const bool digits = !text.empty() && text.size() <= 18 &&
                      std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
  COOPNAV_THROW_UNLESS(digits, "scenario \"" << name << "\": seed \"" << text
                                              << "\" is not a non-negative integer below 10^18");
  return std::stoull(text);
}

}  // namespace

std::string GeneratedScenarioName(ScenarioType type, std::uint64_t seed) {
  return std::string(kGeneratedPrefix) + ToString(type) + ":" + std::to_string(seed);
}

std::vector<std::string> ExpandScenarioPool(const std::string& name) {
  ScenarioType type;
  std::string rest;
  if (!SplitGeneratedName(name, &type, &rest)) return {name};
  const std::size_t dash = rest.find('-');
  if (dash == std::string::npos) return {GeneratedScenarioName(type, ParseSeed(rest, name))};
  const std::uint64_t a = ParseSeed(rest.substr(0, dash), name);
  const std::uint64_t b = ParseSeed(rest.substr(dash + 1), name);
  COOPNAV_THROW_UNLESS(a <= b && b - a < static_cast<std::uint64_t>(kMaxScenarioPool),
                       "scenario pool \"" << name << "\": expected a <= b and at most " << kMaxScenarioPool
                                           << " seeds, got " << a << "-" << b);
  std::vector<std::string> out;
  for (std::uint64_t k = a; k <= b; ++k) out.push_back(GeneratedScenarioName(type, k));
  return out;
}

Scenario LoadScenario(const std::string& name_or_path, double uav_radius) {
  ScenarioType type;
  std::string rest;
  if (SplitGeneratedName(name_or_path, &type, &rest)) {
    COOPNAV_THROW_UNLESS(rest.find('-') == std::string::npos,
                         "scenario \"" << name_or_path << "\" is a pool of several scenarios; expected generated:<type>:<seed>");
    GeneratorOptions options;
    options.uav_radius = uav_radius;
    const std::uint64_t seed = ParseSeed(rest, name_or_path);
    Scenario s = GenerateScenario(type, seed, options);
    s.name = s.source = GeneratedScenarioName(type, seed);
    return s;
  }
  if (IsBuiltinScenario(name_or_path)) {
    return ParseScenario(BuiltinScenarioJson(name_or_path), name_or_path + ".json (built-in)", uav_radius);
  }
  if (!std::filesystem::exists(name_or_path)) {
    std::string names;
    for (const auto& n : BuiltinScenarioNames()) names += (names.empty() ? "" : ", ") + n;
    COOPNAV_THROW(name_or_path << ": no such file and not a built-in scenario (built-in: " << names << ")");
  }
  return ParseScenario(ReadFile(name_or_path), name_or_path, uav_radius);
}

namespace detail {

Scenario LoadNamedScenario(const JsonView& where, bool pools, double uav_radius) {
  const std::string name = where.String();
  try {
    const std::vector<std::string> members = ExpandScenarioPool(name);
    if (members.size() > 1 && !pools) {
      COOPNAV_THROW(name << " is a pool of several scenarios; expected one scenario here");
    }
    return LoadScenario(members.front(), uav_radius);
  } catch (const Error& e) {
    where.Fail("scenario '" + name + "' does not load: " + e.what());
  }
}

}  // namespace detail
}  // namespace coopnav
