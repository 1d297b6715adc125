// Scenarios: the immutable description of one 3D maze (S5). Loaded from JSON (a file or one of
// the built-in names maze_01 ... maze_07, maze_mix) with strict validation; see
// docs/scenario-format.md. Units: metres, seconds; world frame x forward, y left, z up.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace coopnav {

enum class ScenarioType { kBasic, kLocalOptima, kDynamic, kTest };

const char* ToString(ScenarioType type);

// A box obstacle; `yaw` rotates it about the vertical axis through its centre (radians).
struct BoxObstacle {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // metres
  Eigen::Vector3d size = Eigen::Vector3d::Ones();    // full edge lengths, metres
  double yaw = 0.0;                                   // radians
};

// A vertical cylinder standing on the floor.
struct CylinderObstacle {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // (x, y) metres
  double radius = 0.5;                                // metres
  double height = 0.0;                                // metres; 0 = up to the ceiling
};

// A box that moves back and forth between `from` and `to` (its centre) at constant speed,
// reversing at the ends. Its phase at reset comes from the episode RNG.
struct MovingObstacle {
  Eigen::Vector3d size = Eigen::Vector3d::Ones();    // metres
  Eigen::Vector3d from = Eigen::Vector3d::Zero();    // centre at one end, metres
  Eigen::Vector3d to = Eigen::Vector3d::Zero();      // centre at the other end, metres
  double speed = 1.5;                                 // m/s
};

// One start and one goal per agent, (x, y) in metres; flight altitude comes from the UAV config.
struct StartGoalPair {
  std::string id;                        // e.g. "p1"
  std::vector<Eigen::Vector2d> starts;   // (num_agents)
  std::vector<Eigen::Vector2d> goals;    // (num_agents)
};

// A base pair turned into one of its four variants (S5): "p1/fwd", "p1/rev" (starts and goals
// exchanged), "p1/swap" (agents exchanged), "p1/rev+swap".
struct PairVariant {
  std::string id;
  int base_index = 0;
  bool reversed = false;
  bool swapped = false;
  std::vector<Eigen::Vector2d> starts;  // (num_agents)
  std::vector<Eigen::Vector2d> goals;   // (num_agents)
};

struct Scenario {
  std::string name;
  std::string source;  // file path or "builtin:<name>", for messages
  ScenarioType type = ScenarioType::kBasic;
  Eigen::Vector3d bounds_min = Eigen::Vector3d::Zero();          // metres; z = floor
  Eigen::Vector3d bounds_max = Eigen::Vector3d(20.0, 20.0, 3.0);  // metres; z = ceiling
  std::vector<BoxObstacle> boxes;
  std::vector<CylinderObstacle> cylinders;
  std::vector<MovingObstacle> moving;
  int max_steps = 500;
  double tau_eta = 0.80;  // curriculum: required cooperative success rate
  double tau_xi = 0.20;   // curriculum: allowed collision rate
  std::vector<StartGoalPair> pairs;  // base pairs

  int num_agents() const { return pairs.empty() ? 0 : static_cast<int>(pairs.front().starts.size()); }
  // Diagonal of the bounds, d_max of the observation (S6).
  double diagonal() const { return (bounds_max - bounds_min).norm(); }
  // The four variants of every base pair, in the order base0/fwd, base0/rev, base0/swap, ...
  std::vector<PairVariant> Variants() const;
};

// Limits enforced before any large allocation. The extent limit holds for every coordinate and
// length of the file (docs/scenario-format.md).
struct ScenarioLimits {
  int max_agents = 64;
  int max_obstacles = 4096;
  int max_pairs = 256;
  double max_extent_m = 1000.0;
  // Validation work: exact distances between starts or goals and moving-obstacle sweeps (about
  // 0.1 us each). Only points crowded at the edges of thousands of sweeps need that many; such a
  // file is refused as too large to validate rather than checked for minutes.
  long max_sweep_checks = 20000000;
};

// Parses and validates a scenario. `source` names it in error messages. Validation: every field
// type and range, unknown keys, and the geometric checks of S5 (starts and goals inside the
// bounds and collision-free for a UAV of `uav_radius`, an A* path for every pair).
Scenario ParseScenario(const std::string& json_text, const std::string& source, double uav_radius = 0.3,
                       const ScenarioLimits& limits = {});

// A built-in name (maze_01 ... maze_07, maze_mix), a generated one ("generated:<type>:<seed>",
// env/generator.hpp; the scenario's name and source are then that string), or a path to a JSON file.
Scenario LoadScenario(const std::string& name_or_path, double uav_radius = 0.3);

// A scenario pool: "generated:<type>:<a>-<b>" is the generated scenarios of seeds a..b (at most
// kMaxScenarioPool of them), in seed order; any other name is a pool of one, itself. Evaluations
// of a pool spread their episodes over its members (task/rollout.hpp); a training config may
// name pools (curriculum.variety). Throws for a malformed generated name.
inline constexpr int kMaxScenarioPool = 10000;
std::vector<std::string> ExpandScenarioPool(const std::string& name);
// "generated:<type>:<seed>", the name (and source) of a generated scenario loaded by name.
std::string GeneratedScenarioName(ScenarioType type, std::uint64_t seed);

std::vector<std::string> BuiltinScenarioNames();
bool IsBuiltinScenario(const std::string& name);
// The JSON text of a built-in scenario (as in data/scenarios/).
std::string BuiltinScenarioJson(const std::string& name);

}  // namespace coopnav
