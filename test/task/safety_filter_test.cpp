// The safety filter (task/safety_filter): no collision by construction for reasonably started
// UAVs on every built-in maze, the exact QP against brute force, the lag model against the
// simulator's own step, and its wiring into NavEnv, the config and the reward.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/env/scenario.hpp"
#include "coopnav/env/world.hpp"
#include "coopnav/obs/layout.hpp"
#include "coopnav/task/config.hpp"
#include "coopnav/task/nav_env.hpp"
#include "coopnav/task/reward.hpp"
#include "coopnav/task/safety_filter.hpp"

using namespace coopnav;

namespace {

constexpr int kStatic = static_cast<int>(CollisionType::kStatic);
constexpr int kAgent = static_cast<int>(CollisionType::kAgent);
constexpr int kDynamic = static_cast<int>(CollisionType::kDynamic);

const Eigen::Vector3d kNowhere(-1e3, -1e3, 1.8);  // a goal no UAV reaches

// An empty 20 m x 20 m x 3 m arena with two agents, plus optional extra obstacles (JSON objects).
Scenario Arena(const std::string& obstacles = "") {
  return ParseScenario(R"({"name":"arena","type":"test","bounds":{"min":[0,0,0],"max":[20,20,3]},"obstacles":[)" +
                           obstacles + R"(],"pairs":[{"starts":[[3,3],[3,17]],"goals":[[17,3],[17,17]]}]})",
                       "arena.json");
}

SafetyConfig FilterOn(MovingEstimate moving = MovingEstimate::kScan) {
  SafetyConfig c;
  c.enabled = true;
  c.moving = moving;
  return c;
}

// The S2 lag's blend a = exp(-dt / tau_v): v' = a v + (1 - a) v_cmd.
double LagA(const SimConfig& sim) { return std::exp(-sim.dt / sim.uav.tau_v); }

// An upper bound of the distance a UAV needs to stop when it closes on a flat surface at `speed`:
// all of its speed towards the surface and the brake of one axis only (the full command away
// along one axis: (1 - a) v_max per step; a surface at an angle gets the brake of both axes).
// `v_max` is the axis's full speed (v_max_xy; v_max_z for vertical motion).
double BrakingDistance(const SimConfig& sim, double speed, double v_max) {
  const double a = LagA(sim), brake = (1.0 - a) * v_max;
  double d = 0.0;
  for (double s = a * speed - brake; s > 0.0; s = a * s - brake) d += s * sim.dt;
  return d;
}

// Horizontal clearance of a UAV at (x, y): every built-in obstacle spans floor to ceiling, so the
// clearance at mid-height is the one to the nearest wall (floor and ceiling are 1.2 m away there).
double WallClearance(const WorldModel& model, const Eigen::Vector3d& p) {
  const Scenario& s = model.scenario();
  return model.StaticClearance({p.x(), p.y(), 0.5 * (s.bounds_min.z() + s.bounds_max.z())});
}

// Distance from the UAV sphere at p to moving box m (xy only: the boxes span the height).
double MovingClearance(const WorldModel& model, const WorldState& state, std::size_t m, const Eigen::Vector3d& p) {
  const Eigen::Vector2d half = 0.5 * model.scenario().moving[m].size.head<2>();
  const Eigen::Vector2d q = (p - state.moving_center[m]).head<2>().cwiseAbs() - half;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0) - model.config().uav.radius;
}

// A reset episode in which only agent 0 flies: the others have arrived and hover at their starts
// (obstacles with the full barrier share), and agent 0's goal is out of reach.
void ResetSoloEpisode(const WorldModel& model, std::uint64_t seed, int variant, WorldState* state) {
  model.Reset(seed, variant, state);
  for (int i = 1; i < state->num_agents(); ++i) {
    state->arrived[i] = 1;
    state->arrival_step[i] = 0;
    state->goal[i] = state->position[i];
  }
  state->goal[0] = kNowhere;
}

// Agent 0 fits at p: no static contact, 0.5 m clear of the hovering agents and the moving boxes.
bool PoseIsFree(const WorldModel& model, const WorldState& state, const Eigen::Vector3d& p) {
  if (model.CollidesStatic(p)) return false;
  for (int j = 1; j < state.num_agents(); ++j)
    if ((p - state.position[j]).norm() < 2.0 * model.config().uav.radius + 0.5) return false;
  for (std::size_t m = 0; m < model.scenario().moving.size(); ++m)
    if (MovingClearance(model, state, m, p) < 0.5) return false;
  return true;
}

// Puts agent 0 at (p, v) and starts the filter's episode from there.
void PlaceAgent0(const WorldModel& model, const Eigen::Vector3d& p, const Eigen::Vector3d& v, WorldState* state,
                 SafetyFilter* filter) {
  state->position[0] = p;
  state->velocity[0] = v;
  model.UpdateLidar(state);
  filter->Reset(*state);
}

// Full horizontal speed along the shortest LiDAR return of agent 0 that is not another UAV.
Eigen::Vector3d NearestWallCommand(const WorldModel& model, const WorldState& state) {
  const SimConfig& sim = model.config();
  const int n = sim.lidar.num_rays;
  const Eigen::Vector3d sensor = state.position[0] + Eigen::Vector3d(0, 0, sim.lidar.mount_height);
  int best = -1;
  for (int k = 0; k < n; ++k) {
    const double angle = 2.0 * M_PI * k / n;
    const Eigen::Vector3d hit =
        sensor + state.lidar_ranges(0, k) * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0);
    bool teammate = false;
    for (int j = 1; j < state.num_agents(); ++j)
      teammate = teammate || (hit - state.position[j]).norm() < sim.uav.radius + 0.1;
    if (!teammate && (best < 0 || state.lidar_ranges(0, k) < state.lidar_ranges(0, best))) best = k;
  }
  const double angle = 2.0 * M_PI * best / n;
  const Eigen::Vector2d e(std::cos(angle), std::sin(angle));
  return Eigen::Vector3d(e.x(), e.y(), 0.0) / e.cwiseAbs().maxCoeff();
}

struct Flight {
  int static_step = -1;   // first step with a static collision (1-based), -1 if none
  int agent_step = -1;    // ... an agent collision
  int dynamic_step = -1;  // ... a dynamic collision
  int corrected = 0;      // steps at which the filter changed agent 0's command
  int infeasible = 0;     // steps at which agent 0's filter had no feasible command
  double min_gap = std::numeric_limits<double>::infinity();  // min |x_0 - x_1| - 2r over the flight, m
};

// Flies up to `steps` control steps with constant commands `nominal` (N, 3), through the filter
// if one is given (commands -> SafetyFilter::Apply -> WorldModel::Step, as NavEnv does).
Flight Fly(const WorldModel& model, SafetyFilter* filter, WorldState* state, const Eigen::MatrixX3d& nominal,
           int steps) {
  Flight f;
  std::vector<SafetyOutcome> outcomes;
  Eigen::MatrixX3d commands;
  const double r = model.config().uav.radius;
  for (int t = 1; t <= steps && !state->done; ++t) {
    commands = nominal;
    if (filter) {
      filter->Apply(model, *state, &commands, &outcomes);
      f.corrected += outcomes[0].corrected;
      f.infeasible += !outcomes[0].feasible;
    }
    model.Step(commands, state);
    for (int i = 0; i < state->num_agents(); ++i) {
      if (state->collided[i][kStatic] && f.static_step < 0) f.static_step = t;
      if (state->collided[i][kAgent] && f.agent_step < 0) f.agent_step = t;
      if (state->collided[i][kDynamic] && f.dynamic_step < 0) f.dynamic_step = t;
    }
    if (state->num_agents() > 1)
      f.min_gap = std::min(f.min_gap, (state->position[0] - state->position[1]).norm() - 2 * r);
  }
  return f;
}

std::string Describe(const Eigen::Vector3d& x) {
  std::ostringstream s;
  s.precision(17);
  s << "(" << x.x() << ", " << x.y() << ", " << x.z() << ")";
  return s.str();
}

// The commands of the static sweep, all at full speed.
enum class Drive : int { kNearestWall = 0, kRandom, kDiagonal, kUp, kDown, kCount };
const char* DriveName(int k) {
  static const char* names[] = {"nearest wall", "random", "diagonal", "up", "down"};
  return names[k];
}

struct SweepCounts {
  int tried = 0;       // poses flown
  int excluded = 0;    // poses drawn but not flown: no command could stop them (see StaticSweep)
  int near = 0;        // flown poses within 1 m of a wall
  int corrected = 0;   // flown poses at which the filter changed a command
  int unfiltered = 0;  // flown poses that hit a wall without the filter (the sweep is not easy)
  int static_collisions = 0, agent_collisions = 0, dynamic_collisions = 0;
  std::vector<std::string> failures;
};

// Draws random poses of agent 0 on `name` and flies each for 30 steps with a constant command at
// full speed, with the filter and (as a control) without it. Agent 1 hovers at its start.
SweepCounts StaticSweep(const std::string& name, MovingEstimate moving, int poses, std::uint64_t seed) {
  const SimConfig sim;
  const WorldModel model(LoadScenario(name), sim);
  SafetyFilter filter(FilterOn(moving), sim);
  const Scenario& s = model.scenario();
  const double r = sim.uav.radius;
  Rng rng(seed);
  SweepCounts counts;
  WorldState state = model.MakeState();
  while (counts.tried < poses) {
    ResetSoloEpisode(model, rng.NextU64(), static_cast<int>(rng.UniformInt(model.variants().size())), &state);
    // A free pose at least 5 cm inside the bounds at altitude [0.5, 2.5] m; half of the draws
    // are kept only within 1 m of a wall, so that most poses start close to one.
    const bool near_wall = rng.Uniform() < 0.5;
    Eigen::Vector3d p;
    do {
      p = Eigen::Vector3d(rng.Uniform(s.bounds_min.x() + r + 0.05, s.bounds_max.x() - r - 0.05),
                          rng.Uniform(s.bounds_min.y() + r + 0.05, s.bounds_max.y() - r - 0.05), rng.Uniform(0.5, 2.5));
    } while (!PoseIsFree(model, state, p) || (near_wall && WallClearance(model, p) > 1.0));
    const Eigen::Vector3d v(rng.Uniform(-2, 2), rng.Uniform(-2, 2), rng.Uniform(-1, 1));
    const double wall = WallClearance(model, p);
    // Exclusion: a pose closer to a wall than the braking-distance bound at its horizontal speed
    // may be a crash already under way, which no command (so no filter) can prevent. (Vertically
    // nothing is excluded: at z >= 0.5 m and |v_z| <= 1 m/s the bound, 0.05 m, is below the
    // 0.2 m clearance to floor and ceiling.)
    if (wall < BrakingDistance(sim, v.head<2>().norm(), sim.uav.v_max_xy)) {
      ++counts.excluded;
      continue;
    }
    PlaceAgent0(model, p, v, &state, &filter);

    const int kind = counts.tried % static_cast<int>(Drive::kCount);
    Eigen::Vector3d u = Eigen::Vector3d::Zero();
    switch (static_cast<Drive>(kind)) {
      case Drive::kNearestWall: u = NearestWallCommand(model, state); break;
      case Drive::kRandom: {
        const double angle = rng.Uniform(0.0, 2.0 * M_PI);
        const Eigen::Vector2d e(std::cos(angle), std::sin(angle));
        u << e / e.cwiseAbs().maxCoeff(), rng.Uniform(-1, 1);
        break;
      }
      case Drive::kDiagonal:
        u = Eigen::Vector3d(rng.Uniform() < 0.5 ? -1 : 1, rng.Uniform() < 0.5 ? -1 : 1, rng.Uniform() < 0.5 ? -1 : 1);
        break;
      case Drive::kUp: u = Eigen::Vector3d(0, 0, 1); break;
      case Drive::kDown: u = Eigen::Vector3d(0, 0, -1); break;
      case Drive::kCount: break;
    }
    Eigen::MatrixX3d nominal = Eigen::MatrixX3d::Zero(state.num_agents(), 3);
    nominal.row(0) = u.transpose();
    WorldState bare = state;
    counts.unfiltered += Fly(model, nullptr, &bare, nominal, 30).static_step >= 0;
    const Flight f = Fly(model, &filter, &state, nominal, 30);
    ++counts.tried;
    counts.near += wall <= 1.0;
    counts.corrected += f.corrected > 0;
    counts.static_collisions += f.static_step >= 0;
    counts.agent_collisions += f.agent_step >= 0;
    counts.dynamic_collisions += f.dynamic_step >= 0;
    if (f.static_step >= 0 || f.agent_step >= 0) {
      std::ostringstream why;
      why << name << " (moving " << ToString(moving) << "): " << (f.static_step >= 0 ? "static" : "agent")
          << " collision at step " << std::max(f.static_step, f.agent_step) << " from position " << Describe(p)
          << " velocity " << Describe(v) << " command " << Describe(u) << " (" << DriveName(kind)
          << "), wall clearance " << wall << ", dynamic collision at step " << f.dynamic_step << ", "
          << f.infeasible << " infeasible steps";
      counts.failures.push_back(why.str());
    }
  }
  return counts;
}

}  // namespace

// 3000 poses flown (1970 of them within 1 m of a wall), 85 excluded; without the filter 2851 of
// the 3000 flights hit something static. Dynamic collisions (a box sweeping into a UAV that
// cannot outrun it) are not counted against the filter here. (The same sweep with 30000 poses
// also passes; it takes 30 s.)
TEST_CASE("SafetyFilter keeps a UAV started anywhere off the walls of every built-in maze", "[task][safety]") {
  int tried = 0, excluded = 0, near = 0, corrected = 0, unfiltered = 0;
  for (const std::string& name : BuiltinScenarioNames()) {
    std::vector<MovingEstimate> estimates{MovingEstimate::kScan};
    if (!LoadScenario(name).moving.empty()) estimates.push_back(MovingEstimate::kTruth);
    for (MovingEstimate moving : estimates) {
      const SweepCounts c = StaticSweep(name, moving, 300, 1000 + tried);
      tried += c.tried;
      excluded += c.excluded;
      near += c.near;
      corrected += c.corrected;
      unfiltered += c.unfiltered;
      INFO(name << " moving " << ToString(moving) << ": " << c.tried << " poses flown, " << c.excluded
                << " excluded, " << c.unfiltered << " hit a wall without the filter");
      for (const std::string& f : c.failures) UNSCOPED_INFO(f);
      CHECK(c.static_collisions == 0);
      CHECK(c.agent_collisions == 0);
    }
  }
  INFO(tried << " poses flown (" << near << " near a wall), " << excluded << " excluded, " << corrected
             << " corrected, " << unfiltered << " hit a wall without the filter");
  CHECK(tried == 3000);
  CHECK(excluded < tried / 10);
  CHECK(near > tried / 2);
  CHECK(unfiltered > tried / 4);  // the control: most of these flights crash unfiltered
  CHECK(corrected > unfiltered);
}

TEST_CASE("SafetyFilter pushes a UAV that starts inside the margin back out without contact", "[task][safety]") {
  const SimConfig sim;
  const SafetyConfig sc = FilterOn();
  const double r = sim.uav.radius, inside = 0.4 * sc.margin;  // 2 cm from contact, within the 5 cm margin
  SECTION("arena wall, corner, ceiling and floor") {
    const WorldModel model(Arena(), sim);
    SafetyFilter filter(sc, sim);
    WorldState state = model.MakeState();
    const double x = 20.0 - r - inside, lo = r + inside, top = 3.0 - r - inside;
    const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> cases = {
        {{x, 10, 1.5}, {1, 0, 0}},                 // wall ahead
        {{x, 20.0 - r - inside, 1.5}, {1, 1, 0}},  // into the corner
        {{10, 10, top}, {0, 0, 1}},                // ceiling
        {{10, 10, lo}, {0, 0, -1}},                // floor
        {{x, lo, lo}, {1, -1, -1}},                // wall, wall and floor at once
    };
    for (const auto& [p, u] : cases) {
      INFO("position " << Describe(p) << " command " << Describe(u));
      ResetSoloEpisode(model, 1, 0, &state);
      PlaceAgent0(model, p, Eigen::Vector3d::Zero(), &state, &filter);
      const double before = model.StaticClearance(p);
      REQUIRE(before > 0.0);
      REQUIRE(before < sc.margin);
      Eigen::MatrixX3d nominal = Eigen::MatrixX3d::Zero(2, 3);
      nominal.row(0) = u.transpose();
      const Flight f = Fly(model, &filter, &state, nominal, 30);
      CHECK(f.static_step < 0);
      CHECK(f.corrected == 30);
      CHECK(model.StaticClearance(state.position[0]) > before);  // h(k+1) >= (1 - gamma) h(k) with h < 0: out
    }
  }
  SECTION("random poses inside the margin of maze_04 and maze_06 walls") {
    int flown = 0;
    for (const char* name : {"maze_04", "maze_06"}) {
      const WorldModel model(LoadScenario(name), sim);
      SafetyFilter filter(sc, sim);
      WorldState state = model.MakeState();
      Rng rng(std::string(name) == "maze_04" ? 4 : 6);
      for (int k = 0; k < 100; ++k) {
        ResetSoloEpisode(model, rng.NextU64(), 0, &state);
        Eigen::Vector3d p;
        double wall;
        do {
          p = Eigen::Vector3d(rng.Uniform(0.3, 19.7), rng.Uniform(0.3, 19.7), rng.Uniform(0.5, 2.5));
          wall = WallClearance(model, p);
        } while (wall <= 0.0 || wall >= sc.margin || !PoseIsFree(model, state, p));
        // Slow enough that the full brake stops it within the first step (a |v| <= (1 - a) v_max),
        // the rest of the velocity at random.
        const double speed = rng.Uniform() * (1.0 - LagA(sim)) * sim.uav.v_max_xy / LagA(sim);
        const double angle = rng.Uniform(0.0, 2.0 * M_PI);
        const Eigen::Vector3d v(speed * std::cos(angle), speed * std::sin(angle), rng.Uniform(-1, 1));
        PlaceAgent0(model, p, v, &state, &filter);
        const Eigen::Vector3d u = NearestWallCommand(model, state);
        Eigen::MatrixX3d nominal = Eigen::MatrixX3d::Zero(state.num_agents(), 3);
        nominal.row(0) = u.transpose();
        const Flight f = Fly(model, &filter, &state, nominal, 30);
        INFO(name << " position " << Describe(p) << " velocity " << Describe(v) << " command " << Describe(u)
                  << " wall clearance " << wall);
        CHECK(f.static_step < 0);
        CHECK(f.agent_step < 0);
        CHECK(WallClearance(model, state.position[0]) > wall);
        ++flown;
      }
    }
    CHECK(flown == 200);
  }
}

namespace {

// Two UAVs in the empty arena at (p, v), flying constant commands u for 50 steps; agent 1 hovers
// (arrived) if `hover1`.
Flight FlyPair(const SafetyConfig& sc, const Eigen::Vector3d& p0, const Eigen::Vector3d& v0, const Eigen::Vector3d& u0,
               const Eigen::Vector3d& p1, const Eigen::Vector3d& v1, const Eigen::Vector3d& u1, bool hover1) {
  const SimConfig sim;
  static const WorldModel model(Arena(), sim);
  SafetyFilter filter(sc, sim);
  WorldState state = model.MakeState();
  model.Reset(1, 0, &state);
  state.position = {p0, p1};
  state.velocity = {v0, hover1 ? Eigen::Vector3d::Zero() : v1};
  state.goal = {kNowhere, hover1 ? p1 : kNowhere};
  state.arrived = {0, static_cast<char>(hover1)};
  model.UpdateLidar(&state);
  filter.Reset(state);
  Eigen::MatrixX3d nominal(2, 3);
  nominal.row(0) = u0.transpose();
  nominal.row(1) = u1.transpose();
  return Fly(model, &filter, &state, nominal, 50);
}

}  // namespace

TEST_CASE("SafetyFilter keeps two UAVs flown at each other at full speed apart", "[task][safety]") {
  const SafetyConfig sc = FilterOn();
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  struct Case {
    const char* what;
    Eigen::Vector3d p0, v0, u0, p1, v1, u1;
    bool hover1;
  };
  const std::vector<Case> cases = {
      {"head-on", {7, 10, 1.5}, {2, 0, 0}, {1, 0, 0}, {13, 10, 1.5}, {-2, 0, 0}, {-1, 0, 0}, false},
      {"head-on diagonal", {7, 7, 1.5}, {2, 2, 0}, {1, 1, 0}, {13, 13, 1.5}, {-2, -2, 0}, {-1, -1, 0}, false},
      {"head-on, 0.4 m apart in altitude", {7, 10, 1.3}, {2, 0, 0}, {1, 0, 0},
       {13, 10, 1.7}, {-2, 0, 0}, {-1, 0, 0}, false},
      {"head-on, 0.2 m lateral offset", {7, 10, 1.5}, {2, 0, 0}, {1, 0, 0},
       {13, 10.2, 1.5}, {-2, 0, 0}, {-1, 0, 0}, false},
      {"crossing at right angles", {7, 10, 1.5}, {2, 0, 0}, {1, 0, 0}, {10, 7, 1.5}, {0, 2, 0}, {0, 1, 0}, false},
      {"crossing diagonals", {7, 7, 1.5}, {2, 2, 0}, {1, 1, 0}, {13, 7, 1.5}, {-2, 2, 0}, {-1, 1, 0}, false},
      {"one chasing the other", {6, 10, 1.5}, {2, 0, 0}, {1, 0, 0}, {9, 10, 1.5}, {0.5, 0, 0}, {0.2, 0, 0}, false},
      {"into a hovering UAV", {6, 10, 1.5}, {2, 0, 0}, {1, 0, 0}, {12, 10, 1.5}, zero, zero, true},
      // Along a vertical line of centres only u_z can keep them apart (these collided at steps 8
      // and 6 before the filter bounded u_z by the pairwise barriers).
      {"descending onto a hovering UAV", {10, 10, 2.3}, {0, 0, -1}, {0, 0, -1}, {10, 10, 0.9}, zero, zero, true},
      {"vertical head-on", {10, 10, 2.4}, {0, 0, -1}, {0, 0, -1}, {10, 10, 0.6}, {0, 0, 1}, {0, 0, 1}, false},
      {"descending at a slant onto a hovering UAV", {9.5, 10, 2.3}, {0.5, 0, -1}, {0.3, 0, -1},
       {10, 10, 0.9}, zero, zero, true},
      {"diagonally into a hovering UAV", {6, 6, 1.5}, {2, 2, 0}, {1, 1, 0}, {10, 10, 1.5}, zero, zero, true},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    const Flight f = FlyPair(sc, c.p0, c.v0, c.u0, c.p1, c.v1, c.u1, c.hover1);
    CHECK(f.agent_step < 0);
    CHECK(f.static_step < 0);
    CHECK(f.min_gap > 0.0);
  }

  // Random encounters: both at full speed towards each other from 0.05-3 m apart along a random
  // 3-D direction (half of them level), each at a random velocity. Excluded: pairs closer than
  // the sum of their stopping-distance bounds (horizontal plus vertical, each axis brakes alone).
  const SimConfig sim;
  auto stopping = [&](const Eigen::Vector3d& v) {
    return BrakingDistance(sim, v.head<2>().norm(), sim.uav.v_max_xy) +
           BrakingDistance(sim, std::abs(v.z()), sim.uav.v_max_z);
  };
  Rng rng(22);
  int flown = 0, excluded = 0;
  while (flown < 300) {
    const bool level = flown % 2 == 0;
    const Eigen::Vector3d p0(rng.Uniform(7, 13), rng.Uniform(7, 13), rng.Uniform(0.6, 2.4));
    const double azimuth = rng.Uniform(0.0, 2.0 * M_PI), elevation = level ? 0.0 : rng.Uniform(-1.4, 1.4);
    const Eigen::Vector3d e(std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth),
                            std::sin(elevation));
    const double gap = rng.Uniform(0.05, 3.0);
    const Eigen::Vector3d p1 = p0 + (2 * sim.uav.radius + gap) * e;
    if (p1.z() < 0.6 || p1.z() > 2.4) continue;
    const Eigen::Vector3d v0(rng.Uniform(-2, 2), rng.Uniform(-2, 2), level ? 0.0 : rng.Uniform(-1, 1));
    const Eigen::Vector3d v1(rng.Uniform(-2, 2), rng.Uniform(-2, 2), level ? 0.0 : rng.Uniform(-1, 1));
    const bool hover1 = rng.Uniform() < 0.25;
    if (gap < stopping(v0) + (hover1 ? 0.0 : stopping(v1))) {
      ++excluded;
      continue;
    }
    // Full speed along e: the velocity (v_max_xy e_x, v_max_xy e_y, v_max_z e_z) scaled into the box.
    const Eigen::Vector3d w(e.x(), e.y(), e.z() * sim.uav.v_max_xy / sim.uav.v_max_z);
    const Eigen::Vector3d u0 = w / w.cwiseAbs().maxCoeff();
    const Flight f = FlyPair(sc, p0, v0, u0, p1, v1, -u0, hover1);
    INFO("p0 " << Describe(p0) << " v0 " << Describe(v0) << " p1 " << Describe(p1) << " v1 " << Describe(v1)
               << " u0 " << Describe(u0) << (hover1 ? " (1 hovers)" : ""));
    CHECK(f.agent_step < 0);
    CHECK(f.static_step < 0);
    ++flown;
  }
  INFO(excluded << " excluded");
  CHECK(excluded < flown / 2);
}

TEST_CASE("SafetyFilter keeps full-speed climbs and descents off the ceiling and floor", "[task][safety]") {
  const SimConfig sim;
  const WorldModel model(Arena(), sim);
  SafetyFilter filter(FilterOn(), sim);
  WorldState state = model.MakeState();
  const double r = sim.uav.radius;
  Rng rng(3);
  for (int k = 0; k < 200; ++k) {
    ResetSoloEpisode(model, rng.NextU64(), 0, &state);
    const Eigen::Vector3d p(rng.Uniform(8, 12), rng.Uniform(8, 12), rng.Uniform(0.5, 2.5));
    const Eigen::Vector3d v(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    PlaceAgent0(model, p, v, &state, &filter);
    const Eigen::Vector3d u(0, 0, k % 2 == 0 ? 1.0 : -1.0);
    Eigen::MatrixX3d nominal = Eigen::MatrixX3d::Zero(2, 3);
    nominal.row(0) = u.transpose();
    INFO("position " << Describe(p) << " velocity " << Describe(v) << " command " << Describe(u));
    double z_lo = 3.0, z_hi = 0.0;
    for (int t = 0; t < 30; ++t) {
      Fly(model, &filter, &state, nominal, 1);
      REQUIRE(state.collided[0][kStatic] == 0);
      z_lo = std::min(z_lo, state.position[0].z());
      z_hi = std::max(z_hi, state.position[0].z());
    }
    CHECK(z_lo > r);
    CHECK(z_hi < 3.0 - r);
    // It got where it was sent: within the margin's reach of the ceiling or floor.
    CHECK(std::abs(state.position[0].z() - (u.z() > 0 ? 3.0 - r : r)) < FilterOn().margin + 0.05);
  }
}

TEST_CASE("SafetyFilter returns a command that violates no constraint unchanged", "[task][safety]") {
  const SimConfig sim;
  const WorldModel model(Arena(), sim);
  SafetyFilter filter(FilterOn(), sim);
  WorldState state = model.MakeState();
  Rng rng(4);
  std::vector<SafetyOutcome> outcomes;
  for (int k = 0; k < 200; ++k) {
    model.Reset(k, 0, &state);
    // In the open middle, far from the walls, floor, ceiling and the other UAV (at its start).
    state.position[0] = Eigen::Vector3d(rng.Uniform(9, 11), rng.Uniform(9, 11), rng.Uniform(1.4, 1.6));
    state.velocity[0] = Eigen::Vector3d(rng.Uniform(-2, 2), rng.Uniform(-2, 2), rng.Uniform(-1, 1));
    model.UpdateLidar(&state);
    filter.Reset(state);
    Eigen::MatrixX3d commands(2, 3);
    for (int i = 0; i < 2; ++i)
      for (int c = 0; c < 3; ++c) commands(i, c) = rng.Uniform(-1, 1);
    const Eigen::MatrixX3d nominal = commands;
    filter.Apply(model, state, &commands, &outcomes);
    REQUIRE(outcomes.size() == 2);
    for (int i = 0; i < 2; ++i) {
      for (int c = 0; c < 3; ++c) CHECK(commands(i, c) == nominal(i, c));  // bit-identical
      CHECK_FALSE(outcomes[i].corrected);
      CHECK(outcomes[i].correction == 0.0);
      CHECK(outcomes[i].feasible);
    }
    CHECK(filter.constraints(0).empty());
  }
  // The same through NavEnv: the first steps from the arena's starts change nothing.
  TaskConfig task;
  task.safety = FilterOn();
  NavEnv env(sim, task);
  env.AddScenario(Arena());
  env.Reset(1, 0, 0);
  for (int t = 0; t < 5; ++t) {
    Eigen::MatrixX3d actions(2, 3);
    for (int i = 0; i < 2; ++i)
      for (int c = 0; c < 3; ++c) actions(i, c) = rng.Uniform(-1, 1);
    const StepResult& r = env.Step(actions);
    CHECK(r.info.executed_actions == actions);
    CHECK(r.info.proposed_actions == actions);
    for (int i = 0; i < 2; ++i) CHECK_FALSE(r.info.safety[i].corrected);
  }
}

namespace {
bool FeasibleExactly(const std::vector<Eigen::Vector3d>& rows, const Eigen::Vector2d& u, double tol) {
  if (std::abs(u.x()) > 1.0 + tol || std::abs(u.y()) > 1.0 + tol) return false;
  for (const Eigen::Vector3d& row : rows)
    if (row.x() * u.x() + row.y() * u.y() > row.z() + tol) return false;
  return true;
}
}  // namespace

TEST_CASE("SolveSafetyQp finds the nearest feasible command (brute force over a grid)", "[task][safety]") {
  constexpr int kGrid = 801;
  constexpr double kSpacing = 2.0 / (kGrid - 1);
  Rng rng(5);
  int feasible = 0, infeasible = 0, thin = 0;
  for (int k = 0; k < 300; ++k) {
    std::vector<Eigen::Vector3d> rows(1 + rng.UniformInt(6));
    for (Eigen::Vector3d& row : rows) row = Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    if (k % 10 == 0) rows[0].head<2>().setZero();  // a row independent of u (0 <= b)
    const Eigen::Vector2d u_nom(rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    double grid_best = std::numeric_limits<double>::infinity();
    for (int ix = 0; ix < kGrid; ++ix) {
      for (int iy = 0; iy < kGrid; ++iy) {
        const Eigen::Vector2d c(-1.0 + ix * kSpacing, -1.0 + iy * kSpacing);
        const double d = (c - u_nom).norm();
        if (d < grid_best && FeasibleExactly(rows, c, 0.0)) grid_best = d;
      }
    }
    Eigen::Vector2d u(7, 7);
    const bool ok = SolveSafetyQp(rows, u_nom, &u);
    INFO("case " << k << ": " << rows.size() << " rows, u_nom " << u_nom.transpose() << ", u " << u.transpose()
                 << ", grid distance " << grid_best);
    if (std::isfinite(grid_best)) {
      ++feasible;
      REQUIRE(ok);
      CHECK(FeasibleExactly(rows, u, 1e-9));
      // Exact, so no farther than the nearest feasible grid point (which may be much farther than
      // the optimum when that is an acute vertex between grid points).
      CHECK((u - u_nom).norm() <= grid_best + 1e-9);
      if (FeasibleExactly(rows, u_nom, 0.0)) CHECK(u == u_nom);
    } else if (ok) {
      ++thin;  // a feasible set thinner than the grid
      CHECK(FeasibleExactly(rows, u, 1e-9));
    } else {
      ++infeasible;
      CHECK(u.cwiseAbs().maxCoeff() <= 1.0);
    }
  }
  INFO(feasible << " feasible, " << infeasible << " infeasible, " << thin << " thinner than the grid");
  CHECK(feasible > 100);
  CHECK(infeasible > 20);
}

TEST_CASE("The lag model of SafetyFilter predicts the next clearance of the simulator", "[task][safety]") {
  // A face square to ray k of the LiDAR: the +x boundary wall (ray 0) and a box yawed to
  // 2 pi 50 / 500 (36 degrees), whose face normal is ray 50 and is seen along ray 300.
  const SimConfig sim;
  const double yaw = 2.0 * M_PI * 50 / sim.lidar.num_rays;
  std::ostringstream box;
  box.precision(17);
  box << R"({"box":{"center":[7,10,1.5],"size":[2,4,3],"yaw":)" << yaw << "}}";
  const WorldModel model(Arena(box.str()), sim);
  const SafetyConfig sc = FilterOn();
  const double a = LagA(sim), r = sim.uav.radius, dt = sim.dt;
  const Eigen::Vector2d normal(std::cos(yaw), std::sin(yaw));  // out of the box's +x face
  struct Face {
    Eigen::Vector2d e;   // ray direction towards the face
    Eigen::Vector2d at;  // a point of the face
  };
  const std::vector<Face> faces = {{{1, 0}, {20, 10}}, {-normal, Eigen::Vector2d(7, 10) + normal}};
  Rng rng(6);
  int binding = 0, braking = 0;
  for (const Face& face : faces) {
    for (int k = 0; k < 60; ++k) {
      SafetyFilter filter(sc, sim);
      WorldState state = model.MakeState();
      ResetSoloEpisode(model, 1, 0, &state);
      const double clearance = rng.Uniform(0.1, 1.0);
      const Eigen::Vector2d centre = face.at - (r + clearance) * face.e;
      const Eigen::Vector3d p(centre.x(), centre.y(), 1.5);
      // Closing on the face at up to 1.5 m/s, sliding along it at up to 1.5 m/s.
      const Eigen::Vector2d tangent(-face.e.y(), face.e.x());
      const Eigen::Vector2d v_xy = rng.Uniform(0.0, 1.5) * face.e + rng.Uniform(-1.5, 1.5) * tangent;
      const Eigen::Vector3d v(v_xy.x(), v_xy.y(), 0.0);
      PlaceAgent0(model, p, v, &state, &filter);
      const double d0 = model.StaticClearance(p);
      REQUIRE(d0 == Approx(clearance).margin(1e-9));
      Eigen::MatrixX3d commands = Eigen::MatrixX3d::Zero(2, 3);
      commands.row(0) << rng.Uniform(-1, 1), rng.Uniform(-1, 1), 0.0;
      if (k % 4 != 0 && commands.row(0).head<2>().dot(face.e.transpose()) < 0.0)
        commands.row(0) *= -1.0;  // mostly towards it
      std::vector<SafetyOutcome> outcomes;
      filter.Apply(model, state, &commands, &outcomes);
      const Eigen::Vector2d u = commands.row(0).head<2>().transpose();
      // The filter's model: d' = d - dt e^T (a v + (1 - a) v_max u).
      const double predicted = d0 - dt * face.e.dot(a * v.head<2>() + (1.0 - a) * sim.uav.v_max_xy * u);
      model.Step(commands, &state);
      INFO("face e " << face.e.transpose() << " clearance " << clearance << " v " << v.transpose() << " u "
                     << u.transpose());
      REQUIRE(state.collided[0][kStatic] == 0);
      CHECK(model.StaticClearance(state.position[0]) == Approx(predicted).margin(1e-9));
      // ... and what the filter enforced: h' >= (1 - gamma) h, h = d - margin (up to the LiDAR's
      // float ranges), with equality when the command had to be corrected; when even the full
      // brake cannot meet it, the full brake.
      const double h0 = d0 - sc.margin, h1 = predicted - sc.margin;
      if (!outcomes[0].feasible) {
        ++braking;
        CHECK(face.e.dot(u) == Approx(-face.e.lpNorm<1>()).margin(1e-12));
      } else {
        CHECK(h1 >= (1.0 - sc.gamma) * h0 - 1e-5);
      }
      if (outcomes[0].corrected && outcomes[0].feasible) {
        ++binding;
        CHECK(h1 == Approx((1.0 - sc.gamma) * h0).margin(1e-5));
        // The row of this face: g = (1 - a) v_max e.
        bool found = false;
        for (const Eigen::Vector3d& row : filter.constraints(0))
          found = found || (row.head<2>() - (1.0 - a) * sim.uav.v_max_xy * face.e).norm() < 1e-9;
        CHECK(found);
      }
    }
  }
  CHECK(braking > 0);
  CHECK(binding > 20);
}

TEST_CASE("NavEnv reports proposed and executed actions and stores the configured one", "[task][safety]") {
  // Both UAVs flown at full speed into the first wall on their way: the filter must act.
  auto run = [](bool enabled, ReplayAction replay, int* corrected) {
    TaskConfig task;
    task.safety = FilterOn();
    task.safety.enabled = enabled;
    task.safety.replay_action = replay;
    task.reward.w_safe = 0.5;
    NavEnv env(SimConfig{}, task);
    env.Reset(3, "maze_01", 0);
    const Eigen::MatrixX3d actions = (Eigen::MatrixX3d(2, 3) << 1, 0.3, 0, 1, -0.3, 0).finished();
    *corrected = 0;
    for (int t = 0; t < 80 && !env.done(); ++t) {
      const StepResult& r = env.Step(actions);
      const StepInfo& info = r.info;
      for (int i = 0; i < 2; ++i) {
        // The previous-action entries of the observation hold the executed (filtered) action.
        for (int c = 0; c < kObsPrevActionSize; ++c)
          REQUIRE(r.obs.current(i, kObsPrevActionBegin + c) == static_cast<float>(info.executed_actions(i, c)));
        const SafetyOutcome& o = info.safety[i];
        *corrected += o.corrected;
        if (!enabled) {
          CHECK_FALSE(o.corrected);
          CHECK(o.feasible);
          CHECK(o.correction == 0.0);
          CHECK(o.constraints == 0);
        } else if (!info.arrived[i]) {
          const double moved = (info.executed_actions.row(i) - info.proposed_actions.row(i)).norm();
          CHECK(o.correction == Approx(moved).margin(1e-12));
          CHECK(info.reward_terms[i][static_cast<int>(RewardTerm::kSafety)] ==
                Approx(-0.5 * o.correction * o.correction).margin(1e-12));
        }
      }
      if (!enabled) {
        CHECK(info.proposed_actions == info.executed_actions);
        CHECK(&env.buffer_actions() == &info.executed_actions);
      } else if (replay == ReplayAction::kProposed) {
        CHECK(env.buffer_actions() == info.proposed_actions);
      } else {
        CHECK(env.buffer_actions() == info.executed_actions);
      }
    }
  };
  int corrected = 0;
  run(false, ReplayAction::kProposed, &corrected);
  CHECK(corrected == 0);
  run(true, ReplayAction::kProposed, &corrected);
  CHECK(corrected > 0);
  run(true, ReplayAction::kExecuted, &corrected);
  CHECK(corrected > 0);
}

TEST_CASE("Safety config: bad values name their JSON pointer, the config round-trips", "[task][safety]") {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {R"({"safety": {"gamma": 0}})", "/safety/gamma"},
      {R"({"safety": {"gamma": 2}})", "/safety/gamma"},
      {R"({"safety": {"margin": -1}})", "/safety/margin"},
      {R"({"safety": {"moving": "sideways"}})", "/safety/moving"},
      {R"({"safety": {"replay_action": 3}})", "/safety/replay_action"},
      {R"({"safety": {"bogus": 1}})", "/safety/bogus"},
  };
  for (const auto& [text, pointer] : bad) {
    INFO(text);
    REQUIRE_THROWS_AS(ParseTaskConfig(text, "task.json"), Error);
    REQUIRE_THROWS_WITH(ParseTaskConfig(text, "task.json"), Catch::Contains("task.json") && Catch::Contains(pointer));
  }
  // The filter itself refuses what the parser would.
  SafetyConfig zero_gamma;
  zero_gamma.gamma = 0.0;
  CHECK_THROWS_AS(SafetyFilter(zero_gamma, SimConfig{}), Error);

  TaskConfig c;
  c.safety.enabled = true;
  c.safety.gamma = 0.45;
  c.safety.margin = 0.12;
  c.safety.neighbourhood = 3;
  c.safety.jump = 0.4;
  c.safety.agents = false;
  c.safety.vertical = false;
  c.safety.moving = MovingEstimate::kTruth;
  c.safety.max_obstacle_speed = 3.5;
  c.safety.min_obstacle_speed = 0.25;
  c.safety.replay_action = ReplayAction::kExecuted;
  const SafetyConfig back = ParseTaskConfig(TaskConfigToJson(c), "round.json").safety;
  CHECK(back.enabled == c.safety.enabled);
  CHECK(back.gamma == c.safety.gamma);
  CHECK(back.margin == c.safety.margin);
  CHECK(back.neighbourhood == c.safety.neighbourhood);
  CHECK(back.jump == c.safety.jump);
  CHECK(back.agents == c.safety.agents);
  CHECK(back.vertical == c.safety.vertical);
  CHECK(back.moving == c.safety.moving);
  CHECK(back.max_obstacle_speed == c.safety.max_obstacle_speed);
  CHECK(back.min_obstacle_speed == c.safety.min_obstacle_speed);
  CHECK(back.replay_action == c.safety.replay_action);
  CHECK(TaskConfigToJson(ParseTaskConfig(TaskConfigToJson(c), "round.json")) == TaskConfigToJson(c));
  // Off by default: the paper's system.
  CHECK_FALSE(ParseTaskConfig("{}", "empty.json").safety.enabled);
}

TEST_CASE("The safety reward term is -w_safe times the squared correction", "[task][safety]") {
  for (const double w_safe : {0.5, 0.0}) {
    RewardConfig rc;
    rc.w_safe = w_safe;
    RewardTracker tracker(rc, RewardContext{});
    tracker.Reset({10.0});
    AgentRewardInput in;
    in.distance = 10.0;
    in.to_goal = Eigen::Vector3d(10, 0, 0);
    in.safety_correction = 0.36;  // ||u - u_f||^2 = 0.6^2
    StepRewards out;
    tracker.Compute({in}, &out);
    INFO("w_safe " << w_safe);
    CHECK(out.agent[0][static_cast<int>(RewardTerm::kSafety)] == Approx(-w_safe * 0.36).margin(1e-15));
    CHECK(SafetyCorrectionPenalty(rc, 0.36) == Approx(-w_safe * 0.36).margin(1e-15));
  }
  RewardConfig rc;
  rc.w_safe = 0.5;
  CHECK(SafetyCorrectionPenalty(rc, 0.36) == Approx(-0.18).margin(1e-15));
}
