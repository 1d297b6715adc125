#include "coopnav/task/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "coopnav/core/error.hpp"
#include "coopnav/core/rng.hpp"

namespace coopnav {

bool EpisodeRecord::AllArrived() const {
  return !arrived.empty() && std::all_of(arrived.begin(), arrived.end(), [](char a) { return a != 0; });
}

bool EpisodeRecord::AnyCollision() const {
  return std::any_of(collisions.begin(), collisions.end(), [](int c) { return c > 0; });
}

int EpisodeRecord::ArrivalGap() const {
  if (arrival_step.empty()) return 0;
  const auto [lo, hi] = std::minmax_element(arrival_step.begin(), arrival_step.end());
  return *hi - *lo;
}

int EpisodeRecord::Makespan() const {
  return arrival_step.empty() ? 0 : *std::max_element(arrival_step.begin(), arrival_step.end());
}

double EpisodeRecord::Sct(int i) const {
  const double t_ref = i < static_cast<int>(reference_steps.size()) ? reference_steps[i] : 0.0;
  if (!arrived.at(i) || !(t_ref > 0)) return 0.0;
  return t_ref / std::max(static_cast<double>(arrival_step.at(i)), t_ref);
}

EpisodeOutcome EpisodeRecord::Outcome() const {
  if (AllArrived()) return EpisodeOutcome::kArrived;
  int type = first_collision_type;
  for (int t = 0; type < 0 && t < static_cast<int>(collisions_by_type.size()); ++t)
    if (collisions_by_type[t] > 0) type = t;
  if (type >= 0) return static_cast<EpisodeOutcome>(static_cast<int>(EpisodeOutcome::kStaticCollision) + type);
  return deadlock_step >= 0 ? EpisodeOutcome::kDeadlock : EpisodeOutcome::kTimeout;
}

const char* FlownName(Flown who) {
  static const char* const names[kNumFlown] = {"policy", "filter", "override", "at_goal"};
  return names[static_cast<int>(who)];
}

const char* OutcomeName(EpisodeOutcome outcome) {
  static const char* const names[kNumOutcomes] = {"arrived", "static", "agent", "dynamic", "deadlock", "timeout"};
  return names[static_cast<int>(outcome)];
}

DeadlockMonitor::DeadlockMonitor(DeadlockConfig config) : config_(config) {
  COOPNAV_THROW_UNLESS(config_.window >= 1, "deadlock window: expected >= 1 steps, got " << config_.window);
  COOPNAV_THROW_UNLESS(config_.progress > 0 && std::isfinite(config_.progress),
                       "deadlock progress: expected a positive number of metres, got " << config_.progress);
}

void DeadlockMonitor::Reset(const std::vector<double>& distance) {
  history_.assign(static_cast<std::size_t>(config_.window) + 1, distance);
  step_ = 0;
  first_step_ = -1;
}

void DeadlockMonitor::Step(const std::vector<double>& distance, const std::vector<char>& arrived) {
  COOPNAV_DEMAND(!history_.empty() && distance.size() == history_.front().size() && arrived.size() == distance.size());
  ++step_;
  const std::size_t ring = history_.size();
  history_[static_cast<std::size_t>(step_) % ring] = distance;
  if (first_step_ >= 0 || step_ < config_.window) return;
  // Ring slot of step_ - window: ring = window + 1 slots, so it is the one after step_'s.
  const std::vector<double>& before = history_[static_cast<std::size_t>(step_ + 1) % ring];
  bool flying = false;
  for (std::size_t i = 0; i < distance.size(); ++i) {
    if (arrived[i]) continue;
    flying = true;
    if (before[i] - distance[i] >= config_.progress) return;
  }
  if (flying) first_step_ = step_;
}

double AgentStepRate(double flagged_agent_steps, double agent_steps) {
  return agent_steps > 0 ? flagged_agent_steps / agent_steps : 0.0;
}

Interval WilsonInterval(int successes, int n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double p = static_cast<double>(successes) / n, z2 = z * z;
  const double centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
  const double half = z * std::sqrt(p * (1 - p) / n + z2 / (4.0 * n * n)) / (1.0 + z2 / n);
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

Interval BootstrapMeanInterval(const std::vector<double>& values, int resamples, std::uint64_t seed) {
  return BootstrapRatioInterval(values, std::vector<double>(values.size(), 1.0), resamples, seed);
}

Interval BootstrapRatioInterval(const std::vector<double>& numerators, const std::vector<double>& denominators,
                                int resamples, std::uint64_t seed) {
  COOPNAV_THROW_UNLESS(numerators.size() == denominators.size(), "BootstrapRatioInterval: " << numerators.size()
                                                                     << " numerators but " << denominators.size()
                                                                     << " denominators");
  if (numerators.empty()) return {0.0, 0.0};
  COOPNAV_THROW_UNLESS(resamples >= 10, "bootstrap interval: expected >= 10 resamples, got " << resamples);
  Rng rng(seed);
  const std::size_t n = numerators.size();
  std::vector<double> ratios(static_cast<std::size_t>(resamples));
  for (double& r : ratios) {
    double num = 0.0, den = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t pick = rng.UniformInt(n);
      num += numerators[pick];
      den += denominators[pick];
    }
    r = den != 0.0 ? num / den : 0.0;
  }
  std::sort(ratios.begin(), ratios.end());
  auto at = [&](double q) { return ratios[std::min(ratios.size() - 1, static_cast<std::size_t>(q * (ratios.size() - 1) + 0.5))]; };
  return {at(0.025), at(0.975)};
}

MetricSummary Summarize(const std::vector<EpisodeRecord>& episodes) {
  MetricSummary s;
  s.episodes = static_cast<int>(episodes.size());
  if (episodes.empty()) return s;
  const int n_agents = episodes.front().num_agents();
  int successes = 0, collided = 0;
  std::vector<double> distances, gaps, spl, sct, makespans, lengths, overridden_steps, episode_agent_steps;
  std::array<std::vector<double>, kNumFlown> flown;  // (episodes) agent-steps of each kind
  std::array<int, kNumOutcomes> outcomes{};
  int deadlocked = 0;
  std::vector<double> agent_success(static_cast<std::size_t>(n_agents), 0.0);
  std::vector<std::vector<double>> gate_sum;
  long gate_steps = 0;
  long events = 0, overridden_events = 0;
  long safety_steps = 0;
  double safety_correction = 0.0;
  std::array<int, 3> by_type{};
  for (const EpisodeRecord& e : episodes) {
    for (std::size_t t = 0; t < by_type.size(); ++t) by_type[t] += e.collisions_by_type[t] > 0;
    for (int c : e.collisions) events += c;
    overridden_events += e.overridden_collisions;
    for (int c : e.safety_steps) safety_steps += c;
    safety_correction += e.safety_correction_sum;
    COOPNAV_THROW_UNLESS(e.num_agents() == n_agents, "Summarize: episodes with different agent counts");
    successes += e.AllArrived();
    collided += e.AnyCollision();
    if (e.AllArrived()) {
      gaps.push_back(e.ArrivalGap());
      makespans.push_back(e.Makespan());
    }
    ++outcomes[static_cast<std::size_t>(e.Outcome())];
    deadlocked += e.deadlock_step >= 0;
    for (int k = 0; k < kNumFlown; ++k) flown[k].push_back(static_cast<double>(e.flown_steps[k]));
    lengths.push_back(e.steps);
    long episode_overridden = 0;
    for (int i = 0; i < n_agents; ++i) {
      distances.push_back(e.terminal_distance.at(i));
      agent_success[i] += e.arrived[i] ? 1.0 : 0.0;
      if (!e.intervention_steps.empty()) episode_overridden += e.intervention_steps[i];
      const double l = e.shortest_path.empty() ? 0.0 : e.shortest_path[i];
      const double p = e.path_length.empty() ? 0.0 : e.path_length[i];
      spl.push_back(e.arrived[i] && l > 0 ? l / std::max(p, l) : 0.0);
      sct.push_back(e.Sct(i));
    }
    overridden_steps.push_back(static_cast<double>(episode_overridden));
    episode_agent_steps.push_back(static_cast<double>(e.steps) * n_agents);
    if (!e.gate_weight_sum.empty()) {
      if (gate_sum.empty()) gate_sum.assign(n_agents, std::vector<double>(e.gate_weight_sum.front().size(), 0.0));
      for (int i = 0; i < n_agents; ++i)
        for (std::size_t k = 0; k < gate_sum[i].size(); ++k) gate_sum[i][k] += e.gate_weight_sum[i][k];
      gate_steps += e.steps;
    }
  }
  const int n = s.episodes;
  auto mean = [](const std::vector<double>& v) { return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size(); };
  s.all_arrived_episodes = successes;
  s.collision_episodes = collided;
  s.eta = static_cast<double>(successes) / n;
  s.eta_ci = WilsonInterval(successes, n);
  s.xi = static_cast<double>(collided) / n;
  s.xi_ci = WilsonInterval(collided, n);
  s.terminal_distance = mean(distances);
  s.terminal_distance_ci = BootstrapMeanInterval(distances);
  s.arrival_gap = mean(gaps);
  s.arrival_gap_ci = BootstrapMeanInterval(gaps);
  s.arrival_gap_episodes = static_cast<int>(gaps.size());
  s.spl = mean(spl);
  s.spl_ci = BootstrapMeanInterval(spl);
  s.sct = mean(sct);
  s.sct_ci = BootstrapMeanInterval(sct);
  s.makespan = mean(makespans);
  s.makespan_ci = BootstrapMeanInterval(makespans);
  const double agent_steps = std::accumulate(episode_agent_steps.begin(), episode_agent_steps.end(), 0.0);
  s.intervention_rate = AgentStepRate(std::accumulate(overridden_steps.begin(), overridden_steps.end(), 0.0), agent_steps);
  s.intervention_rate_ci = BootstrapRatioInterval(overridden_steps, episode_agent_steps);
  for (int k = 0; k < kNumFlown; ++k) {
    s.flown_share[k] = AgentStepRate(std::accumulate(flown[k].begin(), flown[k].end(), 0.0), agent_steps);
    s.flown_share_ci[k] = BootstrapRatioInterval(flown[k], episode_agent_steps);
  }
  s.outcome_episodes = outcomes;
  for (int k = 0; k < kNumOutcomes; ++k) {
    s.outcome_rate[k] = static_cast<double>(outcomes[k]) / n;
    s.outcome_ci[k] = WilsonInterval(outcomes[k], n);
  }
  s.deadlock_episodes = deadlocked;
  s.deadlock_rate = static_cast<double>(deadlocked) / n;
  s.deadlock_ci = WilsonInterval(deadlocked, n);
  s.safety_rate = AgentStepRate(static_cast<double>(safety_steps), agent_steps);
  s.safety_correction = safety_steps > 0 ? safety_correction / static_cast<double>(safety_steps) : 0.0;
  s.episode_length = mean(lengths);
  s.episode_length_ci = BootstrapMeanInterval(lengths);
  for (std::size_t t = 0; t < by_type.size(); ++t) s.xi_by_type[t] = static_cast<double>(by_type[t]) / n;
  s.overridden_collision_share = events > 0 ? static_cast<double>(overridden_events) / events : 0.0;
  for (double& a : agent_success) {
    s.per_agent_success_ci.push_back(WilsonInterval(static_cast<int>(a), n));
    a /= n;
  }
  s.per_agent_success = agent_success;
  if (gate_steps > 0) {
    for (auto& row : gate_sum)
      for (double& w : row) w /= gate_steps;
    s.mean_gate_weights = gate_sum;
  }
  return s;
}

}  // namespace coopnav
