#include "coopnav/env/world.hpp"

#include <algorithm>
#include <cmath>

#include "coopnav/core/error.hpp"
#include "coopnav/env/lidar.hpp"
#include "coopnav/env/planning.hpp"
#include "env/collision_world.hpp"
#include "env/geometry2d.hpp"

namespace coopnav {

const char* ToString(CollisionType type) {
  switch (type) {
    case CollisionType::kStatic: return "static";
    case CollisionType::kAgent: return "agent";
    case CollisionType::kDynamic: return "dynamic";
  }
  return "?";
}

bool WorldState::AllArrived() const {
  for (char a : arrived)
    if (!a) return false;
  return !arrived.empty();
}

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

// Stream ids of Rng(seed).Fork(k) for the episode's random draws (WorldState::rng).
constexpr std::uint64_t kPhaseStream = 1;
constexpr std::uint64_t kStartJitterStream = 2;
constexpr std::uint64_t kCommandNoiseStream = 3;

void CheckSimConfig(const SimConfig& c) {
  // Every length, speed and time must be finite: an infinite v_max turns a zero command into
  // 0 * inf = NaN velocities (the first report of a non-finite state traced back to this).
  for (const auto& [name, x] : {std::pair<const char*, double>{"sim.dt", c.dt}, {"sim.uav.radius", c.uav.radius},
                                {"sim.uav.v_max_xy", c.uav.v_max_xy}, {"sim.uav.v_max_z", c.uav.v_max_z},
                                {"sim.uav.tau_v", c.uav.tau_v}, {"sim.uav.takeoff_z", c.uav.takeoff_z},
                                {"sim.uav.r_goal", c.uav.r_goal}, {"sim.uav.r_near", c.uav.r_near},
                                {"sim.lidar.range", c.lidar.range}, {"sim.lidar.mount_height", c.lidar.mount_height},
                                {"sim.lidar.noise_sigma", c.lidar.noise_sigma}, {"sim.start_jitter", c.start_jitter},
                                {"sim.uav.command_sigma", c.uav.command_sigma}}) {
    COOPNAV_THROW_UNLESS(std::isfinite(x), name << ": expected a finite number, got " << x);
  }
  COOPNAV_THROW_UNLESS(c.dt > 0 && c.dt <= 1.0, "sim.dt: expected (0, 1] s, got " << c.dt);
  COOPNAV_THROW_UNLESS(c.uav.radius > 0, "sim.uav.radius: expected > 0, got " << c.uav.radius);
  COOPNAV_THROW_UNLESS(c.uav.tau_v > 0, "sim.uav.tau_v: expected > 0, got " << c.uav.tau_v);
  COOPNAV_THROW_UNLESS(c.uav.v_max_xy > 0 && c.uav.v_max_z > 0, "sim.uav.v_max: expected > 0");
  COOPNAV_THROW_UNLESS(c.uav.r_goal > 0, "sim.uav.r_goal: expected > 0, got " << c.uav.r_goal);
  COOPNAV_THROW_UNLESS(c.lidar.noise_sigma >= 0, "sim.lidar.noise_sigma: expected >= 0");
  COOPNAV_THROW_UNLESS(c.lidar.dropout >= 0 && c.lidar.dropout <= 1, "sim.lidar.dropout: expected [0, 1]");
  COOPNAV_THROW_UNLESS(c.start_jitter >= 0 && c.start_jitter <= 5,
                       "sim.start_jitter: expected [0, 5] m, got " << c.start_jitter);
  COOPNAV_THROW_UNLESS(c.uav.command_sigma >= 0 && c.uav.command_sigma <= 1,
                       "sim.uav.command_sigma: expected [0, 1], got " << c.uav.command_sigma);
}

// The simulator never steps from, or returns, a non-finite state; `when` is "before" or "after"
// step number `step` (1-based).
void CheckStateFinite(const WorldState& s, const char* when, int step) {
  for (int i = 0; i < s.num_agents(); ++i) {
    for (const auto& [field, v] : {std::pair<const char*, const Eigen::Vector3d*>{"position", &s.position[i]},
                                   {"velocity", &s.velocity[i]}}) {
      COOPNAV_THROW_UNLESS(v->allFinite(), "WorldModel::Step: state " << field << " of agent " << i << " is not finite "
                                                                      << when << " step " << step
                                                                      << " (" << v->transpose() << ")");
    }
  }
  for (std::size_t m = 0; m < s.moving_center.size(); ++m) {
    COOPNAV_THROW_UNLESS(s.moving_center[m].allFinite(), "WorldModel::Step: state moving_center of moving obstacle "
                                                             << m << " is not finite " << when << " step "
                                                             << step << " ("
                                                             << s.moving_center[m].transpose() << ")");
  }
}

}  // namespace

WorldModel::WorldModel(Scenario scenario, SimConfig config, int num_agents)
    : scenario_(std::move(scenario)), config_(config) {
  CheckSimConfig(config_);
  COOPNAV_THROW_UNLESS(scenario_.num_agents() >= 1, scenario_.source << ": scenario has no agents");
  COOPNAV_THROW_UNLESS(num_agents >= 0 && num_agents <= 1024, "num_agents: expected 0..1024, got " << num_agents);
  num_agents_ = num_agents == 0 ? scenario_.num_agents() : num_agents;
  variants_ = scenario_.Variants();
  std::vector<Eigen::Vector3d> moving_sizes;
  for (const auto& m : scenario_.moving) moving_sizes.push_back(m.size);
  collision_ = std::make_unique<CollisionWorld>(scenario_, config_.uav.radius, moving_sizes);
  rays_ = std::make_unique<RayCaster>(scenario_, config_.lidar);

  // Extra agents (benchmarks): free start and goal cells drawn from a fixed stream, kept
  // 2.5 radii apart from every other start.
  if (num_agents_ > scenario_.num_agents()) {
    Rng rng(0x5eed5ca1e);
    const double z = config_.uav.takeoff_z, r = config_.uav.radius;
    const detail::CrossSection section(scenario_, z);  // StaticDistance2D's, built once
    std::vector<Eigen::Vector3d> taken;
    for (const auto& v : variants_)
      for (const auto& s : v.starts) taken.emplace_back(s.x(), s.y(), z);
    auto draw = [&]() {
      for (int attempt = 0; attempt < 100000; ++attempt) {
        const Eigen::Vector3d p(rng.Uniform(scenario_.bounds_min.x() + r, scenario_.bounds_max.x() - r),
                                rng.Uniform(scenario_.bounds_min.y() + r, scenario_.bounds_max.y() - r), z);
        if (section.Distance(p.head<2>()) <= 2.0 * r) continue;
        bool clear = true;
        for (const auto& q : taken) clear = clear && (p - q).norm() > 2.5 * r;
        if (!clear) continue;
        taken.push_back(p);
        return p;
      }
      COOPNAV_THROW(scenario_.source << ": no room for " << num_agents_ << " agents");
    };
    for (int i = scenario_.num_agents(); i < num_agents_; ++i) {
      extra_starts_.push_back(draw());
      extra_goals_.push_back(draw());
    }
  }
}

WorldModel::~WorldModel() = default;
WorldModel::WorldModel(WorldModel&&) noexcept = default;
WorldModel& WorldModel::operator=(WorldModel&&) noexcept = default;

WorldState WorldModel::MakeState() const {
  WorldState s;
  const int n = num_agents_;
  const std::size_t m = scenario_.moving.size();
  s.position.assign(n, Eigen::Vector3d::Zero());
  s.velocity.assign(n, Eigen::Vector3d::Zero());
  s.goal.assign(n, Eigen::Vector3d::Zero());
  s.start.assign(n, Eigen::Vector3d::Zero());
  s.action.assign(n, Eigen::Vector3d::Zero());
  s.arrived.assign(n, 0);
  s.arrival_step.assign(n, -1);
  s.collided.assign(n, {0, 0, 0});
  s.collision_count.assign(n, {0, 0, 0});
  s.moving_center.assign(m, Eigen::Vector3d::Zero());
  s.moving_direction.assign(m, 1.0);
  s.lidar_ranges.setConstant(n, config_.lidar.num_rays, static_cast<float>(config_.lidar.range));
  s.lidar_sectors.setOnes(n, config_.lidar.num_sectors);
  return s;
}

bool WorldModel::CollidesStatic(const Eigen::Vector3d& p) const { return collision_->SphereHitsStatic(p); }

double WorldModel::StaticClearance(const Eigen::Vector3d& p) const { return collision_->StaticDistance(p); }

void WorldModel::Reset(std::uint64_t seed, int variant, WorldState* state) const {
  COOPNAV_THROW_UNLESS(variant >= 0 && variant < static_cast<int>(variants_.size()),
                       scenario_.source << ": pair variant " << variant << " out of range (0.." << variants_.size() - 1 << ")");
  if (state->num_agents() != num_agents_ || state->moving_center.size() != scenario_.moving.size() ||
      state->lidar_ranges.cols() != config_.lidar.num_rays) {
    *state = MakeState();
  }
  WorldState& s = *state;
  s.rng = Rng(seed);
  s.variant = variant;
  s.step = 0;
  s.done = false;
  s.truncated = false;
  s.started = true;
  const PairVariant& pv = variants_[variant];
  const double z = config_.uav.takeoff_z;
  const int n0 = scenario_.num_agents();
  for (int i = 0; i < num_agents_; ++i) {
    if (i < n0) {
      s.start[i] = Eigen::Vector3d(pv.starts[i].x(), pv.starts[i].y(), z);
      s.goal[i] = Eigen::Vector3d(pv.goals[i].x(), pv.goals[i].y(), z);
    } else {
      // Extra agents follow the variant's direction too, so "rev" variants reverse them.
      s.start[i] = pv.reversed ? extra_goals_[i - n0] : extra_starts_[i - n0];
      s.goal[i] = pv.reversed ? extra_starts_[i - n0] : extra_goals_[i - n0];
    }
  }
  if (config_.start_jitter > 0) {
    // Rng(seed) is s.rng as seeded: its fork is a sibling of the phase stream, and s.rng (which
    // the LiDAR noise draws from) does not advance.
    Rng jitter_rng = Rng(seed).Fork(kStartJitterStream);
    JitterStarts(&jitter_rng, state);
  }
  s.command_rng = Rng(seed).Fork(kCommandNoiseStream);
  for (int i = 0; i < num_agents_; ++i) {
    s.position[i] = s.start[i];
    s.velocity[i].setZero();
    s.action[i].setZero();
    s.collided[i] = {0, 0, 0};
    s.collision_count[i] = {0, 0, 0};
    const bool at_goal = (s.position[i] - s.goal[i]).norm() < config_.uav.r_goal;
    s.arrived[i] = at_goal;
    s.arrival_step[i] = at_goal ? 0 : -1;
  }
  // Moving obstacles: random phase and direction, redrawn while one overlaps a UAV start.
  Rng phase_rng = s.rng.Fork(kPhaseStream);
  for (std::size_t m = 0; m < scenario_.moving.size(); ++m) {
    const MovingObstacle& mo = scenario_.moving[m];
    for (int attempt = 0; attempt < 64; ++attempt) {
      s.moving_center[m] = mo.from + phase_rng.Uniform() * (mo.to - mo.from);
      s.moving_direction[m] = phase_rng.Uniform() < 0.5 ? -1.0 : 1.0;
      bool overlaps = false;
      for (int i = 0; i < num_agents_ && !overlaps; ++i) {
        overlaps = collision_->SphereHitsMoving(s.position[i], static_cast<int>(m), s.moving_center[m], nullptr);
      }
      if (!overlaps) break;
    }
  }
  s.done = s.AllArrived();
  UpdateLidar(state);
}

void WorldModel::JitterStarts(Rng* rng, WorldState* state) const {
  const double max_radius = config_.start_jitter;
  const double r = config_.uav.radius;
  const double min_gap = 2.0 * r + 0.1;
  std::vector<Eigen::Vector3d>& start = state->start;
  for (int i = 0; i < num_agents_; ++i) {
    const Eigen::Vector3d nominal = start[i];
    for (int attempt = 0; attempt < 32; ++attempt) {
      // Uniform in the disk: radius ~ sqrt(u) spreads the draws evenly over the area.
      const double rho = max_radius * std::sqrt(rng->Uniform());
      const double phi = kTwoPi * rng->Uniform();
      const Eigen::Vector3d p = nominal + Eigen::Vector3d(rho * std::cos(phi), rho * std::sin(phi), 0.0);
      const bool inside = p.x() - r >= scenario_.bounds_min.x() && p.x() + r <= scenario_.bounds_max.x() &&
                          p.y() - r >= scenario_.bounds_min.y() && p.y() + r <= scenario_.bounds_max.y();
      if (!inside || collision_->SphereHitsStatic(p)) continue;
      // Agents before i hold their final starts, agents after i their nominal ones; so whichever
      // start a later agent ends with (a draw or the nominal fallback) was checked against i's.
      bool clear = true;
      for (int j = 0; j < num_agents_ && clear; ++j) clear = j == i || (p - start[j]).norm() >= min_gap;
      if (!clear) continue;
      start[i] = p;
      break;
    }
  }
}

void WorldModel::MoveObstacles(WorldState* state) const {
  const double dt = config_.dt;
  for (std::size_t m = 0; m < scenario_.moving.size(); ++m) {
    const MovingObstacle& mo = scenario_.moving[m];
    const Eigen::Vector3d seg = mo.to - mo.from;
    const double length = seg.norm();
    // Position along the segment in metres, moved and reflected at the ends.
    double u = (state->moving_center[m] - mo.from).dot(seg) / length;
    u += state->moving_direction[m] * mo.speed * dt;
    for (int bounce = 0; bounce < 4 && (u < 0 || u > length); ++bounce) {
      if (u > length) {
        u = 2 * length - u;
        state->moving_direction[m] = -1.0;
      } else if (u < 0) {
        u = -u;
        state->moving_direction[m] = 1.0;
      }
    }
    u = std::clamp(u, 0.0, length);
    state->moving_center[m] = mo.from + (u / length) * seg;
  }
}

void WorldModel::ResolveDynamicContacts(WorldState* state) const {
  // A moving obstacle that sweeps into a UAV pushes it out along the contact normal (S3).
  for (int i = 0; i < num_agents_; ++i) {
    for (std::size_t m = 0; m < scenario_.moving.size(); ++m) {
      ContactInfo contact;
      if (!collision_->SphereHitsMoving(state->position[i], static_cast<int>(m), state->moving_center[m], &contact)) continue;
      state->collided[i][static_cast<int>(CollisionType::kDynamic)] = 1;
      state->position[i] += contact.normal * (contact.depth + 1e-4);
      state->velocity[i].setZero();
    }
  }
}

void WorldModel::MoveAgent(int i, const Eigen::Vector3d& command, WorldState* state) const {
  const UavConfig& uav = config_.uav;
  const double dt = config_.dt;
  const Eigen::Vector3d v_cmd(command.x() * uav.v_max_xy, command.y() * uav.v_max_xy, command.z() * uav.v_max_z);
  // First-order lag tau * dv/dt = v_cmd - v, integrated exactly over one step.
  const double blend = 1.0 - std::exp(-dt / uav.tau_v);
  Eigen::Vector3d& v = state->velocity[i];
  v += blend * (v_cmd - v);
  const Eigen::Vector3d displacement = v * dt;
  // Substeps of at most half the radius, so no obstacle thinner than that can be jumped over.
  const int substeps = std::max(1, static_cast<int>(std::ceil(displacement.norm() / (0.5 * uav.radius))));
  const Eigen::Vector3d delta = displacement / substeps;
  Eigen::Vector3d& p = state->position[i];
  for (int k = 0; k < substeps; ++k) {
    const Eigen::Vector3d next = p + delta;
    int hit = -1;
    if (collision_->SphereHitsStatic(next)) hit = static_cast<int>(CollisionType::kStatic);
    for (std::size_t m = 0; hit < 0 && m < scenario_.moving.size(); ++m) {
      if (collision_->SphereHitsMoving(next, static_cast<int>(m), state->moving_center[m], nullptr)) {
        hit = static_cast<int>(CollisionType::kDynamic);
      }
    }
    for (int j = 0; hit < 0 && j < num_agents_; ++j) {
      if (j != i && collision_->SpheresTouch(next, state->position[j])) hit = static_cast<int>(CollisionType::kAgent);
    }
    if (hit >= 0) {
      state->collided[i][hit] = 1;
      v.setZero();  // stays at the last collision-free substep position
      return;
    }
    p = next;
  }
}

void WorldModel::Step(const Eigen::MatrixX3d& actions, WorldState* state) const {
  WorldState& s = *state;
  COOPNAV_THROW_UNLESS(s.started, "WorldModel::Step called before Reset");
  COOPNAV_THROW_UNLESS(!s.done, "WorldModel::Step called on a finished episode (call Reset)");
  COOPNAV_THROW_UNLESS(actions.rows() == num_agents_,
                       "actions: expected " << num_agents_ << " rows (one per agent), got " << actions.rows());
  for (int i = 0; i < num_agents_; ++i) {
    for (int c = 0; c < 3; ++c) {
      COOPNAV_THROW_UNLESS(std::isfinite(actions(i, c)),
                           "actions: agent " << i << " component " << c << " is not finite (" << actions(i, c) << ")");
    }
  }
  CheckStateFinite(s, "before", s.step + 1);
  for (int i = 0; i < num_agents_; ++i) s.collided[i] = {0, 0, 0};

  MoveObstacles(state);
  ResolveDynamicContacts(state);
  const double command_sigma = config_.uav.command_sigma;
  for (int i = 0; i < num_agents_; ++i) {
    if (s.arrived[i]) {
      // Arrived UAVs hover in place, ignore their action, and remain obstacles for the others.
      s.velocity[i].setZero();
      s.action[i].setZero();
      continue;
    }
    const Eigen::Vector3d a = actions.row(i).transpose().cwiseMax(-1.0).cwiseMin(1.0);
    s.action[i] = a;  // as commanded: the command noise below is not part of the action
    if (command_sigma > 0) {
      Eigen::Vector3d flown;
      for (int c = 0; c < 3; ++c) flown[c] = std::clamp(a[c] + command_sigma * s.command_rng.Normal(), -1.0, 1.0);
      MoveAgent(i, flown, state);
    } else {
      MoveAgent(i, a, state);
    }
  }
  s.step += 1;
  bool any_collision = false;
  for (int i = 0; i < num_agents_; ++i) {
    for (int t = 0; t < kNumCollisionTypes; ++t) {
      s.collision_count[i][t] += s.collided[i][t];
      any_collision = any_collision || s.collided[i][t];
    }
    if (!s.arrived[i] && (s.position[i] - s.goal[i]).norm() < config_.uav.r_goal) {
      s.arrived[i] = 1;
      s.arrival_step[i] = s.step;
    }
  }
  const int limit = CappedSteps(scenario_.max_steps, config_.max_steps);
  s.truncated = !s.AllArrived() && s.step >= limit;
  s.done = s.AllArrived() || s.step >= limit || (config_.terminate_on_collision && any_collision);
  CheckStateFinite(s, "after", s.step);
  UpdateLidar(state);
}

void WorldModel::UpdateLidar(WorldState* state) const {
  const DynamicScene scene{&state->position, config_.uav.radius, &state->moving_center};
  const LidarConfig& lc = config_.lidar;
  const bool noisy = lc.noise_sigma > 0 || lc.dropout > 0;
  for (int i = 0; i < num_agents_; ++i) {
    const Eigen::Vector3d sensor = state->position[i] + Eigen::Vector3d(0, 0, lc.mount_height);
    float* ranges = state->lidar_ranges.row(i).data();
    rays_->CastRays(sensor, i, scene, ranges);
    if (noisy) {
      for (int r = 0; r < lc.num_rays; ++r) {
        if (lc.dropout > 0 && state->rng.Uniform() < lc.dropout) {
          ranges[r] = static_cast<float>(lc.range);
        } else if (lc.noise_sigma > 0 && ranges[r] < lc.range) {
          ranges[r] = static_cast<float>(std::clamp(ranges[r] + lc.noise_sigma * state->rng.Normal(), 0.0, lc.range));
        }
      }
    }
    rays_->Sectors(ranges, state->lidar_sectors.row(i).data());
  }
}

}  // namespace coopnav
