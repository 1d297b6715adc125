#include "coopnav/task/safety_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "coopnav/core/error.hpp"

namespace coopnav {

const char* ToString(MovingEstimate m) {
  switch (m) {
    case MovingEstimate::kOff: return "off";
    case MovingEstimate::kScan: return "scan";
    case MovingEstimate::kTruth: return "truth";
  }
  return "?";
}

const char* ToString(ReplayAction a) {
  switch (a) {
    case ReplayAction::kProposed: return "proposed";
    case ReplayAction::kExecuted: return "executed";
  }
  return "?";
}

namespace {

constexpr double kFeasibleTol = 1e-9;
// A return of a teammate: a hit this close to another UAV's centre belongs to it (its pairwise
// barrier covers it, so the LiDAR row would count it twice).
constexpr double kTeammateHitSlack = 0.05;  // m beyond the radius

bool Feasible(const std::vector<Eigen::Vector3d>& rows, const Eigen::Vector2d& u) {
  if (std::abs(u.x()) > 1.0 + kFeasibleTol || std::abs(u.y()) > 1.0 + kFeasibleTol) return false;
  for (const Eigen::Vector3d& r : rows)
    if (r.x() * u.x() + r.y() * u.y() > r.z() + kFeasibleTol) return false;
  return true;
}

// Largest violation of a row, per unit of its normal (metres-per-step-like units compare across rows).
double WorstViolation(const std::vector<Eigen::Vector3d>& rows, const Eigen::Vector2d& u) {
  double worst = 0.0;
  for (const Eigen::Vector3d& r : rows) {
    const double norm = std::hypot(r.x(), r.y());
    if (norm < 1e-12) {
      worst = std::max(worst, -r.z());  // 0 <= b with no dependence on u
      continue;
    }
    worst = std::max(worst, (r.x() * u.x() + r.y() * u.y() - r.z()) / norm);
  }
  return worst;
}

// The lines g^T u = b a solution can lie on: the rows, then the four sides of the command box.
// Read in place (no copy: the filter runs inside NavEnv::Step).
class CandidateLines {
 public:
  explicit CandidateLines(const std::vector<Eigen::Vector3d>& rows) : rows_(rows) {}
  std::size_t size() const { return rows_.size() + 4; }
  Eigen::Vector3d operator[](std::size_t k) const {
    static const Eigen::Vector3d kBox[4] = {{1.0, 0.0, 1.0}, {-1.0, 0.0, 1.0}, {0.0, 1.0, 1.0}, {0.0, -1.0, 1.0}};
    return k < rows_.size() ? rows_[k] : kBox[k - rows_.size()];
  }
  // The projection of u_nom onto line k; false for a degenerate line.
  bool Projection(std::size_t k, const Eigen::Vector2d& u_nom, Eigen::Vector2d* c) const {
    const Eigen::Vector3d line = (*this)[k];
    const Eigen::Vector2d g = line.head<2>();
    const double gg = g.squaredNorm();
    if (gg < 1e-24) return false;
    *c = u_nom - (g.dot(u_nom) - line.z()) / gg * g;
    return true;
  }
  // The intersection of lines k and l; false when they are parallel.
  bool Vertex(std::size_t k, std::size_t l, Eigen::Vector2d* c) const {
    const Eigen::Vector3d p = (*this)[k], q = (*this)[l];
    const double det = p.x() * q.y() - p.y() * q.x();
    if (std::abs(det) < 1e-12) return false;
    *c = Eigen::Vector2d((p.z() * q.y() - p.y() * q.z()) / det, (p.x() * q.z() - p.z() * q.x()) / det);
    return true;
  }

 private:
  const std::vector<Eigen::Vector3d>& rows_;
};

}  // namespace

bool SolveSafetyQp(const std::vector<Eigen::Vector3d>& rows, const Eigen::Vector2d& u_nom, Eigen::Vector2d* u) {
  if (Feasible(rows, u_nom)) {
    *u = u_nom;
    return true;
  }
  const CandidateLines lines(rows);
  const std::size_t m = lines.size();
  Eigen::Vector2d c;
  double best = std::numeric_limits<double>::infinity();
  auto consider = [&](const Eigen::Vector2d& x) {
    const double d = (x - u_nom).squaredNorm();
    if (d < best && Feasible(rows, x)) {
      best = d;
      *u = x;
    }
  };
  for (std::size_t k = 0; k < m; ++k)
    if (lines.Projection(k, u_nom, &c)) consider(c);
  for (std::size_t k = 0; k < m; ++k)
    for (std::size_t l = k + 1; l < m; ++l)
      if (lines.Vertex(k, l, &c)) consider(c);
  if (best < std::numeric_limits<double>::infinity()) return true;

  // No command meets every row: the one with the smallest worst violation among the same
  // candidates (clipped into the box), the stop command and the eight box directions.
  double least = std::numeric_limits<double>::infinity();
  auto fallback = [&](Eigen::Vector2d x) {
    x = x.cwiseMax(-1.0).cwiseMin(1.0);
    const double v = WorstViolation(rows, x);
    if (v < least - 1e-12 || (v < least + 1e-12 && (x - u_nom).squaredNorm() < (*u - u_nom).squaredNorm())) {
      least = v;
      *u = x;
    }
  };
  fallback(Eigen::Vector2d::Zero());
  for (int x = -1; x <= 1; ++x)
    for (int y = -1; y <= 1; ++y) fallback(Eigen::Vector2d(x, y));
  for (std::size_t k = 0; k < m; ++k) {
    if (lines.Projection(k, u_nom, &c)) fallback(c);
    for (std::size_t l = k + 1; l < m; ++l)
      if (lines.Vertex(k, l, &c)) fallback(c);
  }
  return false;
}

SafetyFilter::SafetyFilter(const SafetyConfig& config, const SimConfig& sim) : config_(config), sim_(sim) {
  COOPNAV_THROW_UNLESS(config.gamma > 0.0 && config.gamma <= 1.0, "safety.gamma: expected (0, 1], got " << config.gamma);
  COOPNAV_THROW_UNLESS(config.margin >= 0.0, "safety.margin: expected >= 0, got " << config.margin);
  COOPNAV_THROW_UNLESS(config.neighbourhood >= 1, "safety.neighbourhood: expected >= 1, got " << config.neighbourhood);
  const int n = sim.lidar.num_rays;
  ray_dir_.resize(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double angle = 2.0 * M_PI * k / n;
    ray_dir_[static_cast<std::size_t>(k)] = Eigen::Vector2d(std::cos(angle), std::sin(angle));
  }
}

void SafetyFilter::Reset(const WorldState& state) {
  const std::size_t n = static_cast<std::size_t>(state.num_agents());
  rows_.resize(n);
  for (auto& r : rows_) {
    r.clear();
    r.reserve(32);
  }
  Observe(state);
}

void SafetyFilter::Observe(const WorldState& state) {
  prev_ranges_ = state.lidar_ranges;
  prev_sensor_.resize(static_cast<std::size_t>(state.num_agents()));
  for (int i = 0; i < state.num_agents(); ++i)
    prev_sensor_[static_cast<std::size_t>(i)] = state.position[i] + Eigen::Vector3d(0, 0, sim_.lidar.mount_height);
}

double SafetyFilter::ApproachSpeed(const WorldModel& model, const WorldState& state, int i, int ray,
                                   const Eigen::Vector2d& hit) const {
  const double w_max = config_.max_obstacle_speed;
  const double dt = sim_.dt;
  if (config_.moving == MovingEstimate::kTruth) {
    const Eigen::Vector2d e = ray_dir_[static_cast<std::size_t>(ray)];
    const auto& moving = model.scenario().moving;
    for (std::size_t m = 0; m < moving.size(); ++m) {
      const Eigen::Vector2d c = state.moving_center[m].head<2>();
      const Eigen::Vector2d half = 0.5 * moving[m].size.head<2>() + Eigen::Vector2d::Constant(0.02);
      if (std::abs(hit.x() - c.x()) > half.x() || std::abs(hit.y() - c.y()) > half.y()) continue;
      const Eigen::Vector3d seg = moving[m].to - moving[m].from;
      const Eigen::Vector2d w = state.moving_direction[m] * moving[m].speed * seg.head<2>() / seg.norm();
      return std::max(0.0, -w.dot(e));  // towards the UAV = against the ray
    }
    return 0.0;
  }
  // Scan: the previous scan, from the previous sensor position, along the line to the same point.
  // A static surface reaches it (up to ray interpolation); one that moved towards the UAV reached
  // farther by w * dt. Across an occluding edge the nearer of the two rays counts (static edges
  // must not look like motion).
  const int n = sim_.lidar.num_rays;
  const Eigen::Vector2d q = hit - prev_sensor_[static_cast<std::size_t>(i)].head<2>();
  const double dist = q.norm();
  double phi = std::atan2(q.y(), q.x());
  if (phi < 0) phi += 2.0 * M_PI;
  const double index = phi / (2.0 * M_PI) * n;
  const int k0 = static_cast<int>(std::floor(index)) % n;
  const int k1 = (k0 + 1) % n;
  const double f = index - std::floor(index);
  const double d0 = prev_ranges_(i, k0), d1 = prev_ranges_(i, k1);
  const double d_prev = std::abs(d0 - d1) > config_.jump ? std::min(d0, d1) : (1.0 - f) * d0 + f * d1;
  const double w = (d_prev - dist) / dt;
  if (w < config_.min_obstacle_speed) return 0.0;
  return std::min(w, w_max);
}

void SafetyFilter::BuildLidarRows(const WorldModel& model, const WorldState& state, int i, double a, double b) {
  const SafetyConfig& c = config_;
  const double dt = sim_.dt, gamma = c.gamma;
  const double rho = sim_.uav.radius + c.margin;
  const double w_max = c.moving == MovingEstimate::kOff ? 0.0 : c.max_obstacle_speed;
  const Eigen::Vector2d v = state.velocity[i].head<2>();
  // Beyond this range no return can bind: the fastest closing (lag, full diagonal command and the
  // fastest surface) uses at most gamma of the clearance.
  const double closing_max = a * v.norm() + b * sim_.uav.v_max_xy * std::sqrt(2.0) + w_max;
  const double bind = rho + w_max * dt + dt * closing_max / gamma;
  const float* d = state.lidar_ranges.row(i).data();
  const int n = sim_.lidar.num_rays;
  const double nearest = state.lidar_sectors.row(i).minCoeff() * sim_.lidar.range;
  if (nearest >= bind) return;
  const Eigen::Vector3d sensor = state.position[i] + Eigen::Vector3d(0, 0, sim_.lidar.mount_height);
  const double teammate = sim_.uav.radius + kTeammateHitSlack;
  std::vector<Eigen::Vector3d>& rows = rows_[static_cast<std::size_t>(i)];
  for (int j = 0; j < n; ++j) {
    const double dj = d[j];
    if (dj >= bind) continue;
    // The first step of the test below, for the immediate neighbours, without the modulo: most
    // rays of a wall fail it.
    const double left = d[j > 0 ? j - 1 : n - 1], right = d[j + 1 < n ? j + 1 : 0];
    if ((left <= dj && dj - left <= c.jump) || (right < dj && dj - right <= c.jump)) continue;
    // A local minimum within +-neighbourhood rays of its continuous stretch (ties go to the
    // first ray of a plateau).
    bool minimum = true;
    for (int side = -1; side <= 1 && minimum; side += 2) {
      double last = dj;
      for (int k = 1; k <= c.neighbourhood; ++k) {
        const double dk = d[((j + side * k) % n + n) % n];
        if (std::abs(dk - last) > c.jump) break;  // an edge: the stretch ends
        if (dk < dj || (side < 0 && dk == dj)) {
          minimum = false;
          break;
        }
        last = dk;
      }
    }
    if (!minimum) continue;
    const Eigen::Vector2d e = ray_dir_[static_cast<std::size_t>(j)];
    const Eigen::Vector2d hit = sensor.head<2>() + dj * e;
    bool teammate_hit = false;
    for (int o = 0; o < state.num_agents() && !teammate_hit; ++o)
      teammate_hit = o != i && (Eigen::Vector3d(hit.x(), hit.y(), sensor.z()) - state.position[o]).norm() < teammate;
    if (teammate_hit && c.agents) continue;
    const double w = w_max > 0.0 ? ApproachSpeed(model, state, i, j, hit) : 0.0;
    const double h = dj - rho - w * dt;
    // dt (e^T v' + w) <= gamma h with v' = a v + b v_max u.
    const Eigen::Vector2d g = b * sim_.uav.v_max_xy * e;
    const double rhs = gamma * h / dt - w - a * e.dot(v);
    if (std::abs(g.x()) + std::abs(g.y()) <= rhs) continue;  // no command in the box can break it
    rows.emplace_back(g.x(), g.y(), rhs);
  }
}

void SafetyFilter::Apply(const WorldModel& model, const WorldState& state, Eigen::MatrixX3d* commands,
                         std::vector<SafetyOutcome>* outcomes) {
  const int n = state.num_agents();
  COOPNAV_THROW_UNLESS(commands->rows() == n && commands->cols() == 3,
                       "SafetyFilter: commands must be (" << n << ", 3), got (" << commands->rows() << ", "
                                                          << commands->cols() << ")");
  COOPNAV_THROW_UNLESS(static_cast<int>(rows_.size()) == n && prev_ranges_.rows() == n,
                       "SafetyFilter::Apply before Reset for " << n << " agents");
  outcomes->assign(static_cast<std::size_t>(n), SafetyOutcome{});
  const SafetyConfig& c = config_;
  const double dt = sim_.dt, gamma = c.gamma;
  const double a = std::exp(-dt / sim_.uav.tau_v), b = 1.0 - a;
  const double r = sim_.uav.radius, rho = r + c.margin;
  const Scenario& s = model.scenario();
  for (int i = 0; i < n; ++i) {
    std::vector<Eigen::Vector3d>& rows = rows_[static_cast<std::size_t>(i)];
    rows.clear();
    if (state.arrived[i]) continue;  // hovers; its command is ignored
    SafetyOutcome& out = (*outcomes)[static_cast<std::size_t>(i)];
    const Eigen::Vector3d u_nom = commands->row(i).transpose();
    const Eigen::Vector3d& x = state.position[i];
    const Eigen::Vector3d& v = state.velocity[i];

    // The pairwise barrier with agent j as g^T u <= rhs in 3-D:
    // dt e^T v_i' <= share gamma h, v_i' = a v + b diag(v_max) u.
    auto barrier = [&](int j, Eigen::Vector3d* g, double* rhs) {
      const Eigen::Vector3d dx = state.position[j] - x;
      const double dist = dx.norm();
      if (j == i || dist < 1e-9) return false;
      const Eigen::Vector3d e = dx / dist;
      const double h = dist - 2.0 * r - c.margin;
      const double share = state.arrived[j] ? 1.0 : 0.5;
      *g = Eigen::Vector3d(b * sim_.uav.v_max_xy * e.x(), b * sim_.uav.v_max_xy * e.y(), b * sim_.uav.v_max_z * e.z());
      *rhs = share * gamma * h / dt - a * e.dot(v);
      return true;
    };

    // Vertical: floor and ceiling bound u_z to an interval.
    double u_z = u_nom.z();
    double z_lo = -1.0, z_hi = 1.0;
    bool z_fixed = false;
    if (c.vertical) {
      const double g = b * sim_.uav.v_max_z;
      const double hi = (gamma * (s.bounds_max.z() - x.z() - rho) / dt - a * v.z()) / g;
      const double lo = (-gamma * (x.z() - s.bounds_min.z() - rho) / dt - a * v.z()) / g;
      out.constraints += 2;
      if (lo > hi) {
        out.feasible = false;  // floor and ceiling both too close: split the difference
        u_z = std::clamp(0.5 * (lo + hi), -1.0, 1.0);
        z_fixed = true;
      } else if (lo > 1.0 || hi < -1.0) {
        out.feasible = false;  // even the full command away from it does not suffice
        u_z = lo > 1.0 ? 1.0 : -1.0;
        z_fixed = true;
      } else {
        z_lo = std::max(lo, -1.0);
        z_hi = std::min(hi, 1.0);
      }
    }
    if (!z_fixed) {
      // u_z is fixed before the horizontal QP, so a barrier along a (near-)vertical line of
      // centres, which the horizontal command cannot meet, must be met here: keep u_z where the
      // full horizontal command away still meets every pairwise barrier. Floor and ceiling win.
      double a_lo = -std::numeric_limits<double>::infinity(), a_hi = std::numeric_limits<double>::infinity();
      Eigen::Vector3d g;
      double rhs;
      for (int j = 0; c.agents && j < n; ++j) {
        if (!barrier(j, &g, &rhs)) continue;
        const double slack = rhs + std::abs(g.x()) + std::abs(g.y());  // g_z u_z <= slack
        if (g.z() > 0.0) a_hi = std::min(a_hi, slack / g.z());
        if (g.z() < 0.0) a_lo = std::max(a_lo, slack / g.z());
      }
      const double lo = std::max(z_lo, a_lo), hi = std::min(z_hi, a_hi);
      if (lo <= hi) {
        u_z = std::clamp(u_nom.z(), lo, hi);
      } else {
        out.feasible = false;
        u_z = std::clamp(0.5 * (lo + hi), z_lo, z_hi);
      }
    }

    BuildLidarRows(model, state, i, a, b);
    for (int j = 0; c.agents && j < n; ++j) {
      Eigen::Vector3d g;
      double rhs;
      if (!barrier(j, &g, &rhs)) continue;
      rhs -= g.z() * u_z;  // u_z is already fixed
      if (std::abs(g.x()) + std::abs(g.y()) <= rhs) continue;  // no command in the box can break it
      rows.emplace_back(g.x(), g.y(), rhs);
    }
    out.constraints += static_cast<int>(rows.size());
    Eigen::Vector2d u_xy = u_nom.head<2>();
    if (!rows.empty()) out.feasible = SolveSafetyQp(rows, u_nom.head<2>(), &u_xy) && out.feasible;
    const Eigen::Vector3d u(u_xy.x(), u_xy.y(), u_z);
    out.correction = (u - u_nom).norm();
    out.corrected = out.correction > 0.0;
    if (out.corrected) commands->row(i) = u.transpose();
  }
  Observe(state);  // this scan is the previous one of the next step
}

}  // namespace coopnav
