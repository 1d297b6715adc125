#include "coopnav/task/policy.hpp"

#include <algorithm>
#include <cmath>

#include "coopnav/core/error.hpp"
#include "coopnav/env/world.hpp"

namespace coopnav {
namespace {
constexpr double kArrivedNorm = 1e-9;  // no horizontal direction to fly in
}

void RandomPolicy::Act(const MultiAgentObs& obs, Rng& rng, Eigen::MatrixX3d* actions) {
  actions->resize(obs.num_agents(), kActionDim);
  for (int i = 0; i < obs.num_agents(); ++i)
    for (int c = 0; c < kActionDim; ++c) (*actions)(i, c) = rng.Uniform(-1.0, 1.0);
}

void GreedyPolicy::Act(const MultiAgentObs& obs, Rng& rng, Eigen::MatrixX3d* actions) {
  actions->resize(obs.num_agents(), kActionDim);
  for (int i = 0; i < obs.num_agents(); ++i) {
    const Eigen::Vector3d g = obs.current.row(i).segment<kObsGoalSize>(kObsGoalBegin).transpose().cast<double>();
    const Eigen::Vector2d xy = g.head<2>();
    const double norm = xy.norm();
    const Eigen::Vector2d dir = norm > kArrivedNorm ? Eigen::Vector2d(xy / norm) : Eigen::Vector2d::Zero();
    (*actions)(i, 0) = dir.x();
    (*actions)(i, 1) = dir.y();
    (*actions)(i, 2) = std::clamp(altitude_gain_ * g.z() * z_scale_, -1.0, 1.0);
  }
}

PlannerConfig FollowerPlanner() {
  PlannerConfig c;
  c.skip_teammates = true;
  return c;
}

PlannerFollowerPolicy::PlannerFollowerPolicy(PlannerConfig planner, OverrideActionConfig action)
    : planner_(planner), action_(action) {}

PlannerFollowerPolicy::~PlannerFollowerPolicy() = default;

void PlannerFollowerPolicy::Reset(int /*num_agents*/) { plans_.reset(); }

void PlannerFollowerPolicy::Act(const MultiAgentObs& /*obs*/, Rng& /*rng*/, Eigen::MatrixX3d* /*actions*/) {
  COOPNAV_THROW("the follower policy flies on each UAV's own LiDAR scans: call ActInWorld (RunEpisode does)");
}

void PlannerFollowerPolicy::ActInWorld(const WorldModel& model, const WorldState& s, const MultiAgentObs& /*obs*/,
                                       Rng& /*rng*/, Eigen::MatrixX3d* actions) {
  const int n = s.num_agents();
  // The episode's first step: fresh maps, holding the scans at the start. Later steps add the
  // scans of the agents still flying, as the planned escape's maps do.
  if (s.step == 0 || !plans_) {
    const Scenario& scenario = model.scenario();
    const Eigen::Vector2d lo = scenario.bounds_min.head<2>(), hi = scenario.bounds_max.head<2>();
    const double cells = std::ceil((hi.x() - lo.x()) / planner_.cell) * std::ceil((hi.y() - lo.y()) / planner_.cell);
    COOPNAV_THROW_UNLESS(cells * n <= kMaxFollowerCells,
                         "follower policy: " << n << " sensed maps of " << cells << " cells (" << scenario.name
                                             << ", planner cell " << planner_.cell << " m) exceed the limit of "
                                             << kMaxFollowerCells << " cells (kMaxFollowerCells)");
    plans_ = std::make_unique<PlannedEscape>(planner_, model.config());
    plans_->Resize(n, lo, hi);
    plans_->Reset(s);
  } else {
    plans_->Observe(s);
  }
  actions->resize(n, kActionDim);
  for (int i = 0; i < n; ++i) {
    if (s.arrived[i]) {  // hovers; the simulator ignores its action
      actions->row(i).setZero();
      continue;
    }
    const Eigen::Vector3d to_goal = s.goal[i] - s.position[i];
    const std::optional<double> bearing = plans_->Bearing(s, i, /*replan=*/false);
    const double angle = bearing ? *bearing : std::atan2(to_goal.y(), to_goal.x());
    actions->row(i) = OverrideAction(angle, s.position[i].z(), s.goal[i].z(), action_).transpose();
  }
}

namespace {

// The scripted policies: the one table their names are compared in.
struct ScriptedEntry {
  std::string name;
  std::unique_ptr<Policy> (*make)(double z_scale);
};

const std::vector<ScriptedEntry>& ScriptedTable() {
  static const std::vector<ScriptedEntry> table = {
      {"random", [](double) -> std::unique_ptr<Policy> { return std::make_unique<RandomPolicy>(); }},
      {"greedy", [](double z_scale) -> std::unique_ptr<Policy> { return std::make_unique<GreedyPolicy>(z_scale); }},
      {"follower", [](double) -> std::unique_ptr<Policy> { return std::make_unique<PlannerFollowerPolicy>(FollowerPlanner()); }},
  };
  return table;
}

}  // namespace

const std::vector<std::string>& ScriptedPolicyNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const ScriptedEntry& e : ScriptedTable()) out.push_back(e.name);
    return out;
  }();
  return names;
}

std::unique_ptr<Policy> MakeScriptedPolicy(const std::string& name, double z_scale) {
  for (const ScriptedEntry& e : ScriptedTable())
    if (e.name == name) return e.make(z_scale);
  std::string expected;
  for (const std::string& n : ScriptedPolicyNames()) expected += (expected.empty() ? "" : ", ") + n;
  COOPNAV_THROW("unknown scripted policy '" << name << "' (expected one of " << expected << ")");
}

bool IsScriptedPolicy(const std::string& name) {
  const std::vector<std::string>& names = ScriptedPolicyNames();
  return std::find(names.begin(), names.end(), name) != names.end();
}

}  // namespace coopnav
