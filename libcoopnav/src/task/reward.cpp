#include "coopnav/task/reward.hpp"

#include <algorithm>
#include <cmath>

#include "coopnav/core/error.hpp"
#include "coopnav/obs/omega.hpp"

namespace coopnav {
namespace {

double Positive(double x) { return std::max(0.0, x); }
constexpr double kTinyNorm = 1e-9;  // below this a velocity or goal vector has no direction
constexpr int kHalfSectors = kNumSectors / 2;

}  // namespace

const char* ToString(RewardTerm term) {
  switch (term) {
    case RewardTerm::kProgress: return "progress";
    case RewardTerm::kDistance: return "distance";
    case RewardTerm::kCorridor: return "corridor";
    case RewardTerm::kNovelty: return "novelty";
    case RewardTerm::kLoop: return "loop";
    case RewardTerm::kProximity: return "proximity";
    case RewardTerm::kAlignment: return "alignment";
    case RewardTerm::kLocalOptima: return "local_optima";
    case RewardTerm::kCollision: return "collision";
    case RewardTerm::kArrival: return "arrival";
    case RewardTerm::kSafety: return "safety";
    case RewardTerm::kCount: break;
  }
  return "?";
}

const char* ToString(TeamRewardTerm term) {
  switch (term) {
    case TeamRewardTerm::kSync: return "sync";
    case TeamRewardTerm::kSpread: return "spread";
    case TeamRewardTerm::kArrivalGap: return "arrival_gap";
    case TeamRewardTerm::kEvents: return "events";
    case TeamRewardTerm::kTeamCollision: return "team_collision";
    case TeamRewardTerm::kCount: break;
  }
  return "?";
}

double Sum(const RewardBreakdown& b) {
  double s = 0.0;
  for (double x : b) s += x;
  return s;
}
double Sum(const TeamRewardBreakdown& b) {
  double s = 0.0;
  for (double x : b) s += x;
  return s;
}

double ProgressReward(const RewardConfig& c, double best_distance, double distance) {
  return c.w_d * Positive(best_distance - distance);
}

double DistancePenalty(const RewardConfig& c, double distance) { return -c.w_p * distance; }

bool GoalOccluded(const SectorReadings& sectors, double range, const Eigen::Vector3d& to_goal) {
  const double horizontal = to_goal.head<2>().norm();
  const int k = SectorOfDirection(to_goal.x(), to_goal.y());
  return sectors[k] * range < horizontal;
}

double CorridorKappa(const SectorReadings& sectors, double theta, bool goal_occluded) {
  if (!goal_occluded) return 0.0;
  int opposite_pairs = 0;
  for (int k = 0; k < kHalfSectors; ++k)
    opposite_pairs += (sectors[k] < theta && sectors[k + kHalfSectors] < theta) ? 1 : 0;
  return std::clamp(0.5 * opposite_pairs, 0.0, 1.0);
}

double CorridorReward(const RewardConfig& c, double distance, double kappa) {
  return c.w_p * distance * c.beta * kappa + c.w_c * kappa;
}

double NoveltyReward(const RewardConfig& c, int previous_visits) {
  return c.w_n / std::sqrt(static_cast<double>(previous_visits) + 1.0);
}

double LoopPenalty(const RewardConfig& c, double unique_ratio, double rho_target) {
  return -c.w_l * Positive(rho_target - unique_ratio);
}

double ProximityPenalty(const RewardConfig& c, double min_range) {
  return -(c.w_s1 * Positive(c.tau_1 - min_range) + c.w_s2 * Positive(c.tau_2 - min_range));
}

double GoalAlignment(const Eigen::Vector3d& velocity, const Eigen::Vector3d& to_goal, bool goal_occluded) {
  if (goal_occluded) return 0.0;
  const double nv = velocity.norm(), ng = to_goal.norm();
  if (nv < kTinyNorm || ng < kTinyNorm) return 0.0;
  return std::clamp(velocity.dot(to_goal) / (nv * ng), -1.0, 1.0);
}

double AlignmentReward(const RewardConfig& c, double alpha, double delta_progress) {
  return c.w_align * alpha + c.w_prog * delta_progress * alpha;
}

double LocalOptimaPenalty(const RewardConfig& c, bool triggered) { return triggered ? -c.w_opt : 0.0; }

double CollisionPenalty(const RewardConfig& c, const std::array<char, kNumCollisionTypes>& collided) {
  double p = 0.0;
  if (collided[static_cast<int>(CollisionType::kStatic)]) p += c.p_static;
  if (collided[static_cast<int>(CollisionType::kAgent)]) p += c.p_agent;
  if (collided[static_cast<int>(CollisionType::kDynamic)]) p += c.p_dynamic;
  return -p;
}

double NormalisedProgress(double distance, double initial_distance) {
  if (initial_distance <= 0.0) return 1.0;
  return std::clamp(1.0 - distance / initial_distance, 0.0, 1.0);
}

double ArrivalReward(const RewardConfig& c, double distance, double initial_distance, double r_near, bool arrived,
                     ArrivalMilestones* paid) {
  double r = 0.0;
  if (!paid->progressive && (arrived || NormalisedProgress(distance, initial_distance) >= c.progressive_fraction)) {
    paid->progressive = true;
    r += c.r_progressive;
  }
  if (!paid->near && (arrived || distance < r_near)) {
    paid->near = true;
    r += c.r_near;
  }
  if (!paid->arrived && arrived) {
    paid->arrived = true;
    r += c.r_arrive;
  }
  return r;
}

double TeamSyncReward(const RewardConfig& c, const std::vector<double>& distances,
                      const std::vector<double>& initial_distances) {
  double s = 1.0;
  for (std::size_t i = 0; i < distances.size(); ++i)
    s = std::min(s, NormalisedProgress(distances[i], initial_distances[i]));
  return c.c_1 * s;
}

double TeamSpreadPenalty(const RewardConfig& c, const std::vector<double>& distances, double d_max) {
  if (distances.empty()) return 0.0;
  const auto [lo, hi] = std::minmax_element(distances.begin(), distances.end());
  return -c.c_2 * (*hi - *lo) / d_max;
}

double ArrivalGapPenalty(const RewardConfig& c, int first_arrival_step, int last_arrival_step, int horizon) {
  return -c.c_3 * static_cast<double>(last_arrival_step - first_arrival_step) / horizon;
}

double TeamEventBonus(const RewardConfig& c, bool all_arrived, bool all_near, bool all_progressive,
                      TeamMilestones* paid) {
  double r = 0.0;
  if (all_arrived && !paid->all_arrived) {
    paid->all_arrived = true;
    r += c.b_all_arrived;
  }
  if (all_near && !paid->all_near) {
    paid->all_near = true;
    r += c.b_all_near;
  }
  if (all_progressive && !paid->all_progressive) {
    paid->all_progressive = true;
    r += c.b_all_progressive;
  }
  return r;
}

double SafetyCorrectionPenalty(const RewardConfig& c, double squared_correction) {
  return -c.w_safe * squared_correction;
}

double TeamCollisionPenalty(const RewardConfig& c, bool any_collision) {
  return any_collision ? -c.b_team_collision : 0.0;
}

RewardTracker::RewardTracker(const RewardConfig& config, const RewardContext& context)
    : config_(config), context_(context) {
  COOPNAV_THROW_UNLESS(context.d_max > 0.0, "reward: d_max must be positive, got " << context.d_max);
  COOPNAV_THROW_UNLESS(context.horizon > 0, "reward: horizon must be positive, got " << context.horizon);
}

void RewardTracker::Reset(const std::vector<double>& initial_distances) {
  const std::size_t n = initial_distances.size();
  initial_ = initial_distances;
  best_ = initial_distances;
  previous_ = initial_distances;
  was_arrived_.assign(n, 0);
  milestones_.assign(n, ArrivalMilestones{});
  team_milestones_ = TeamMilestones{};
  gap_paid_ = false;
  distances_.resize(n);
}

void RewardTracker::Compute(const std::vector<AgentRewardInput>& agents, StepRewards* out) {
  const std::size_t n = agents.size();
  COOPNAV_THROW_UNLESS(n == initial_.size(),
                       "RewardTracker: " << n << " agents but reset with " << initial_.size());
  out->agent.resize(n);
  out->agent_total.resize(static_cast<Eigen::Index>(n));
  bool any_collision = false, all_arrived = true, all_near = true, all_progressive = true;
  int first_arrival = -1, last_arrival = -1;
  for (std::size_t i = 0; i < n; ++i) {
    const AgentRewardInput& a = agents[i];
    RewardBreakdown& b = out->agent[i];
    b.fill(0.0);
    distances_[i] = a.distance;
    for (char c : a.collided) any_collision = any_collision || c != 0;
    all_arrived = all_arrived && a.arrived;
    all_near = all_near && (a.arrived || a.distance < context_.r_near);
    all_progressive = all_progressive && (a.arrived || NormalisedProgress(a.distance, initial_[i]) >=
                                                           config_.progressive_fraction);
    if (a.arrived) {
      first_arrival = first_arrival < 0 ? a.arrival_step : std::min(first_arrival, a.arrival_step);
      last_arrival = std::max(last_arrival, a.arrival_step);
    }
    if (!was_arrived_[i]) {
      const bool occluded = GoalOccluded(a.sectors, context_.lidar_range, a.to_goal);
      const double kappa = CorridorKappa(a.sectors, context_.theta, occluded);
      const double alpha = GoalAlignment(a.velocity, a.to_goal, occluded);
      const double delta_p = initial_[i] > 0.0 ? (previous_[i] - a.distance) / initial_[i] : 0.0;
      b[static_cast<int>(RewardTerm::kProgress)] = ProgressReward(config_, best_[i], a.distance);
      b[static_cast<int>(RewardTerm::kDistance)] = DistancePenalty(config_, a.distance);
      b[static_cast<int>(RewardTerm::kCorridor)] = CorridorReward(config_, a.distance, kappa);
      b[static_cast<int>(RewardTerm::kNovelty)] = NoveltyReward(config_, a.previous_visits);
      b[static_cast<int>(RewardTerm::kLoop)] = LoopPenalty(config_, a.unique_ratio, context_.rho_target);
      b[static_cast<int>(RewardTerm::kProximity)] = ProximityPenalty(config_, a.min_range);
      b[static_cast<int>(RewardTerm::kAlignment)] = AlignmentReward(config_, alpha, delta_p);
      b[static_cast<int>(RewardTerm::kLocalOptima)] = LocalOptimaPenalty(config_, a.local_optima_triggered);
      b[static_cast<int>(RewardTerm::kCollision)] = CollisionPenalty(config_, a.collided);
      b[static_cast<int>(RewardTerm::kArrival)] =
          ArrivalReward(config_, a.distance, initial_[i], context_.r_near, a.arrived, &milestones_[i]);
      b[static_cast<int>(RewardTerm::kSafety)] = SafetyCorrectionPenalty(config_, a.safety_correction);
      best_[i] = std::min(best_[i], a.distance);
      previous_[i] = a.distance;
    }
    out->agent_total[static_cast<Eigen::Index>(i)] = Sum(b);
    was_arrived_[i] = a.arrived ? 1 : 0;
  }
  TeamRewardBreakdown& t = out->team;
  t.fill(0.0);
  t[static_cast<int>(TeamRewardTerm::kSync)] = TeamSyncReward(config_, distances_, initial_);
  t[static_cast<int>(TeamRewardTerm::kSpread)] = TeamSpreadPenalty(config_, distances_, context_.d_max);
  if (all_arrived && n > 0 && !gap_paid_) {
    // Paid once, at the step the last agent arrives (S7).
    gap_paid_ = true;
    t[static_cast<int>(TeamRewardTerm::kArrivalGap)] =
        ArrivalGapPenalty(config_, first_arrival, last_arrival, context_.horizon);
  }
  t[static_cast<int>(TeamRewardTerm::kEvents)] =
      TeamEventBonus(config_, all_arrived, all_near, all_progressive, &team_milestones_);
  t[static_cast<int>(TeamRewardTerm::kTeamCollision)] = TeamCollisionPenalty(config_, any_collision);
  out->team_total = Sum(t);
  out->total = out->team_total + out->agent_total.sum();
}

}  // namespace coopnav
