// Procedural scenarios of the four built-in families (env/generator.hpp; the recipes are in
// docs/scenario-format.md, "Generated scenarios"). A layout is drawn from the project's Rng,
// written as scenario JSON (coordinates rounded to 1 cm) and validated by ParseScenario; a
// layout that fails any check is discarded and the next attempt draws a fresh one from its own
// forked stream, so the result depends only on (type, seed, options).
#include "coopnav/env/generator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <vector>

#include "coopnav/core/error.hpp"
#include "coopnav/core/rng.hpp"
#include "coopnav/env/config.hpp"
#include "coopnav/env/planning.hpp"
#include "env/geometry2d.hpp"

namespace coopnav {
namespace {

using Vec2 = Eigen::Vector2d;
// Insertion-ordered, so the file reads name, type, ... like the hand-written ones.
using OrderedJson = nlohmann::ordered_json;

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxAttempts = 200;
constexpr double kCeiling = 3.0;          // m, arena height (floor at 0), as every built-in maze
constexpr double kWallThickness = 0.2;    // m
constexpr double kBoundaryInset = 0.1;    // m: a wall reaching the boundary ends here; its cap closes the rest
constexpr double kGap = 1.6;              // m, smallest free gap between unrelated obstacles
constexpr double kBoundaryGap = 1.6;      // m, smallest gap between a free-standing obstacle and the bounds
constexpr double kPointClearance = 1.2;   // m, obstacle footprint to any start or goal
constexpr double kEdgeMarginMin = 2.0;    // m, start/goal to the arena edge they sit at
constexpr double kLateralMargin = 2.5;    // m, start/goal to the side edges
constexpr double kMinAgentSpacing = 1.5;  // m, between the agents of a pair

// ---------------------------------------------------------------------------------------------
// 2D footprints for the clearance rules: a union of capsules (segments with a radius) and
// optionally a convex hull (a pocket's or box's inside counts as occupied).

struct Capsule {
  Vec2 a, b;
  double r = 0.0;
};

struct Shape {
  std::vector<Capsule> parts;
  std::vector<Vec2> hull;  // convex polygon, either orientation; empty: none
};

Vec2 Perp(const Vec2& v) { return {-v.y(), v.x()}; }
Vec2 Rotate(const Vec2& v, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}
double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

double PointSegmentDistance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

bool SegmentsIntersect(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = Cross(b - a, c - a), d2 = Cross(b - a, d - a);
  const double d3 = Cross(d - c, a - c), d4 = Cross(d - c, b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)) && d1 != 0 && d2 != 0 && d3 != 0 && d4 != 0;
}

double SegmentSegmentDistance(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  if (SegmentsIntersect(a, b, c, d)) return 0.0;
  return std::min({PointSegmentDistance(a, c, d), PointSegmentDistance(b, c, d), PointSegmentDistance(c, a, b),
                   PointSegmentDistance(d, a, b)});
}

bool InsideConvex(const std::vector<Vec2>& hull, const Vec2& p) {
  if (hull.size() < 3) return false;
  bool pos = false, neg = false;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const double c = Cross(hull[(i + 1) % hull.size()] - hull[i], p - hull[i]);
    pos = pos || c > 0;
    neg = neg || c < 0;
  }
  return !(pos && neg);
}

double Distance(const Shape& s, const Vec2& p) {
  if (InsideConvex(s.hull, p)) return 0.0;
  double d = std::numeric_limits<double>::infinity();
  for (const Capsule& c : s.parts) d = std::min(d, PointSegmentDistance(p, c.a, c.b) - c.r);
  return std::max(d, 0.0);
}

double Distance(const Shape& s, const Shape& t) {
  for (const Capsule& c : t.parts)
    if (InsideConvex(s.hull, c.a)) return 0.0;
  for (const Capsule& c : s.parts)
    if (InsideConvex(t.hull, c.a)) return 0.0;
  double d = std::numeric_limits<double>::infinity();
  for (const Capsule& c : s.parts)
    for (const Capsule& e : t.parts) d = std::min(d, SegmentSegmentDistance(c.a, c.b, e.a, e.b) - c.r - e.r);
  return std::max(d, 0.0);
}

// Smallest distance from the footprint to the arena's edges (negative: it pokes out).
double BoundsGap(const Shape& s, const Vec2& size) {
  double g = std::numeric_limits<double>::infinity();
  for (const Capsule& c : s.parts)
    for (const Vec2& p : {c.a, c.b})
      g = std::min({g, p.x() - c.r, size.x() - p.x() - c.r, p.y() - c.r, size.y() - p.y() - c.r});
  return g;
}

Shape WallShape(const Vec2& from, const Vec2& to) {
  // The wall box is capped by half its thickness at each end (ParseWall).
  const Vec2 u = (to - from).normalized() * (0.5 * kWallThickness);
  return Shape{{Capsule{from - u, to + u, 0.5 * kWallThickness}}, {}};
}

std::array<Vec2, 4> BoxCorners(const Vec2& center, const Vec2& size, double yaw) {
  const Vec2 ex = Rotate(Vec2(0.5 * size.x(), 0), yaw), ey = Rotate(Vec2(0, 0.5 * size.y()), yaw);
  return {center - ex - ey, center + ex - ey, center + ex + ey, center - ex + ey};
}

Shape BoxShape(const Vec2& center, const Vec2& size, double yaw) {
  const auto k = BoxCorners(center, size, yaw);
  Shape s;
  for (int i = 0; i < 4; ++i) s.parts.push_back(Capsule{k[i], k[(i + 1) % 4], 0.0});
  s.hull.assign(k.begin(), k.end());
  return s;
}

Shape DiscShape(const Vec2& center, double radius) { return Shape{{Capsule{center, center, radius}}, {}}; }

// ---------------------------------------------------------------------------------------------
// The layout being drawn: what goes into the JSON, plus every footprint for the clearance rules.

struct Wall {
  Vec2 from, to;
};

struct Layout {
  Vec2 size = Vec2(30, 30);
  Vec2 reference = Vec2(30, 30);  // FamilySize of the type: the area the counts are drawn for
  double uav_radius = 0.3;
  std::vector<Wall> walls;
  std::vector<BoxObstacle> boxes;
  std::vector<CylinderObstacle> cylinders;
  std::vector<MovingObstacle> moving;
  std::vector<StartGoalPair> pairs;
  std::vector<int> pair_axis;        // (pairs) 0 = x, 1 = y, -1 = diagonal
  std::vector<Shape> shapes;         // static footprints placed so far
  std::vector<Shape> clutter_avoid;  // regions clutter keeps out of (straight routes, open area)
  std::vector<std::string> features; // for the description, in placement order
  int short_walls = 0;               // clutter walls, for the description
  int max_steps = 500;
  double tau_eta = 0.8, tau_xi = 0.2;

  std::vector<Vec2> Points() const {
    std::vector<Vec2> out;
    for (const auto& p : pairs) {
      out.insert(out.end(), p.starts.begin(), p.starts.end());
      out.insert(out.end(), p.goals.begin(), p.goals.end());
    }
    return out;
  }
  double Area() const { return size.x() * size.y(); }
  double MinSide() const { return size.minCoeff(); }
  // Dimension scale for arenas smaller than 25 m: 0.8 at the built-in 20 m of the basic and
  // local-optima mazes (U pockets 2.4-4.8 m wide, maze_04's are 4 m), 0.5 at 12.5 m and below.
  double Scale() const { return std::clamp(MinSide() / 25.0, 0.5, 1.0); }
  // Count scale: obstacle counts grow with the area relative to the family's built-in arena.
  double CountScale() const { return std::max(0.4, Area() / (reference.x() * reference.y())); }
};

int ScaledCount(double base, const Layout& l, int at_least) {
  return std::max(at_least, static_cast<int>(std::lround(base * l.CountScale())));
}

int UniformIntIn(Rng& rng, int lo, int hi) {  // inclusive
  return lo + static_cast<int>(rng.UniformInt(static_cast<std::uint64_t>(hi - lo + 1)));
}

// Accepts `shape` if it keeps `gap` from every placed footprint, kPointClearance from every
// start and goal, `boundary_gap` from the bounds (negative: not checked, for walls meant to
// reach the boundary) and, for clutter, out of the clutter-free regions.
bool TryPlace(Layout* l, const Shape& shape, double gap, double boundary_gap, bool clutter) {
  if (boundary_gap >= 0 && BoundsGap(shape, l->size) < boundary_gap) return false;
  // A wall meant to reach the boundary ends kBoundaryInset inside; its capsule reaches 0.1 m out.
  if (boundary_gap < 0 && BoundsGap(shape, l->size) < -0.5 * kWallThickness - 1e-6) return false;
  // A larger UAV than the default 0.3 m needs the extra room too.
  const double point_clearance = kPointClearance + std::max(0.0, l->uav_radius - 0.3);
  for (const Vec2& p : l->Points())
    if (Distance(shape, p) < point_clearance) return false;
  for (const Shape& s : l->shapes)
    if (Distance(shape, s) < gap) return false;
  if (clutter)
    for (const Shape& s : l->clutter_avoid)
      if (Distance(shape, s) <= 0.0) return false;
  l->shapes.push_back(shape);
  return true;
}

// ---------------------------------------------------------------------------------------------
// Start-goal pairs: the agents of a pair start a few metres apart near one edge (or corner) and
// fly to the opposite edge (or corner), as in the built-in mazes.

// Lateral coordinates of `n` agents within [lo, hi], spaced 3-12 m (2 agents) or 3-6 m apart,
// less where the edge is short.
std::vector<double> Lanes(Rng& rng, int n, double lo, double hi) {
  if (n == 1) return {rng.Uniform(lo, hi)};
  const double room = (hi - lo) / (n - 1);
  const double s_hi = std::min(n == 2 ? 12.0 : 6.0, room);
  const double s_lo = std::min(3.0, s_hi);
  const double s = rng.Uniform(s_lo, s_hi);
  const double spread = s * (n - 1);
  const double first = rng.Uniform(lo, std::max(lo, hi - spread));
  std::vector<double> out;
  for (int i = 0; i < n; ++i) out.push_back(first + i * s);
  return out;
}

// direction: 0 +x, 1 -x, 2 +y, 3 -y.
StartGoalPair AxisPair(Rng& rng, const Layout& l, int n, int direction) {
  const int k = direction / 2;  // axis of flight
  const bool forward = direction % 2 == 0;
  const double length = l.size[k], width = l.size[1 - k];
  const double margin_hi = std::min(4.0, kEdgeMarginMin + 0.08 * length);
  const double start_along = rng.Uniform(kEdgeMarginMin, margin_hi);
  const double goal_along = length - rng.Uniform(kEdgeMarginMin, margin_hi);
  const std::vector<double> start_lat = Lanes(rng, n, kLateralMargin, width - kLateralMargin);
  const std::vector<double> goal_lat = Lanes(rng, n, kLateralMargin, width - kLateralMargin);
  StartGoalPair p;
  for (int i = 0; i < n; ++i) {
    Vec2 s, g;
    s[k] = forward ? start_along : length - start_along;
    g[k] = forward ? goal_along : length - goal_along;
    s[1 - k] = start_lat[i];
    g[1 - k] = goal_lat[i];
    p.starts.push_back(s);
    p.goals.push_back(g);
  }
  return p;
}

// From near corner `corner` (0: (0,0), 1: (X,0), 2: (X,Y), 3: (0,Y)) to near the opposite one;
// the agents stand side by side across the diagonal.
StartGoalPair DiagonalPair(Rng& rng, const Layout& l, int n, int corner) {
  const Vec2 lo(0, 0), hi = l.size;
  const std::array<Vec2, 4> corners = {lo, Vec2(hi.x(), lo.y()), hi, Vec2(lo.x(), hi.y())};
  const Vec2 c0 = corners[corner], c1 = corners[(corner + 2) % 4];
  const Vec2 u = (c1 - c0).normalized(), v = Perp(u);
  const double s = rng.Uniform(3.0, std::min(6.0, 0.25 * l.MinSide()));
  const double half = 0.5 * s * (n - 1);
  // Inward distance along each axis so that the outermost agent keeps kEdgeMarginMin.
  const double need = kEdgeMarginMin + half * std::max(std::abs(v.x()), std::abs(v.y()));
  auto anchor = [&](const Vec2& corner_point, double inset) {
    const double ix = corner_point.x() < 0.5 * hi.x() ? 1.0 : -1.0, iy = corner_point.y() < 0.5 * hi.y() ? 1.0 : -1.0;
    return Vec2(corner_point.x() + inset * ix, corner_point.y() + inset * iy);
  };
  const Vec2 a = anchor(c0, rng.Uniform(need, need + 2.0)), b = anchor(c1, rng.Uniform(need, need + 2.0));
  StartGoalPair p;
  for (int i = 0; i < n; ++i) {
    const double off = -half + i * s;
    p.starts.push_back(a + off * v);
    p.goals.push_back(b + off * v);
  }
  return p;
}

// `main_axis` >= 0 puts every pair along that axis (dynamic mazes); otherwise the first pair
// picks an axis or a diagonal and the others mostly cross it.
void MakePairs(Rng& rng, Layout* l, int num_pairs, int n, int main_axis) {
  const bool diagonal_ok = n <= 3 && main_axis < 0;
  for (int b = 0; b < num_pairs; ++b) {
    StartGoalPair p;
    int axis;
    if (main_axis >= 0) {
      axis = main_axis;
    } else if (b == 0) {
      axis = (diagonal_ok && rng.Uniform() < 0.25) ? -1 : static_cast<int>(rng.UniformInt(2));
    } else {
      const int first = l->pair_axis.front();
      const double r = rng.Uniform();
      if (diagonal_ok && r < 0.2) axis = -1;
      else if (first >= 0 && r < 0.7) axis = 1 - first;  // crossing the first pair's routes
      else axis = first >= 0 ? first : static_cast<int>(rng.UniformInt(2));
    }
    if (axis < 0) p = DiagonalPair(rng, *l, n, static_cast<int>(rng.UniformInt(4)));
    else p = AxisPair(rng, *l, n, 2 * axis + static_cast<int>(rng.UniformInt(2)));
    p.id = "p" + std::to_string(b + 1);
    l->pairs.push_back(std::move(p));
    l->pair_axis.push_back(axis);
  }
}

// ---------------------------------------------------------------------------------------------
// Building blocks.

void AddWall(Layout* l, const Vec2& from, const Vec2& to) { l->walls.push_back(Wall{from, to}); }

// A wall perpendicular to `axis` at coordinate `at`, spanning the arena from boundary to boundary
// except for the open lateral intervals `openings` (sorted, disjoint). False if it would touch a
// start or goal or cross a placed obstacle (nothing is added then).
bool PlaceCrossWall(Layout* l, int axis, double at, const std::vector<std::pair<double, double>>& openings) {
  const double width = l->size[1 - axis];
  auto point = [&](double lateral) {
    Vec2 p;
    p[axis] = at;
    p[1 - axis] = lateral;
    return p;
  };
  std::vector<std::pair<double, double>> pieces;
  double from = kBoundaryInset;
  for (const auto& o : openings) {
    if (o.first - from > 0.3) pieces.push_back({from, o.first});
    from = o.second;
  }
  if (width - kBoundaryInset - from > 0.3) pieces.push_back({from, width - kBoundaryInset});
  std::vector<Shape> shapes;
  Layout trial = *l;
  for (const auto& piece : pieces) {
    // The caps extend each piece by half the thickness: shorten the ends that face an opening.
    const double a = piece.first + (piece.first > kBoundaryInset + 1e-9 ? 0.5 * kWallThickness : 0.0);
    const double b = piece.second - (piece.second < width - kBoundaryInset - 1e-9 ? 0.5 * kWallThickness : 0.0);
    if (!TryPlace(&trial, WallShape(point(a), point(b)), kGap, -1.0, false)) return false;
    AddWall(&trial, point(a), point(b));
  }
  *l = std::move(trial);
  return true;
}

// Door intervals: `count` doors of `lo`..`hi` m width at random places in [from, to], at least
// 3 m of wall between them; empty if they do not fit.
std::vector<std::pair<double, double>> Doors(Rng& rng, int count, double lo, double hi, double from, double to) {
  for (int tries = 0; tries < 20; ++tries) {
    std::vector<std::pair<double, double>> doors;
    bool ok = true;
    for (int d = 0; d < count && ok; ++d) {
      const double w = rng.Uniform(lo, hi);
      if (to - from < w + 3.0) return {};
      const double c = rng.Uniform(from + 1.5 + 0.5 * w, to - 1.5 - 0.5 * w);
      for (const auto& o : doors) ok = ok && (c - 0.5 * w > o.second + 3.0 || c + 0.5 * w < o.first - 3.0);
      doors.push_back({c - 0.5 * w, c + 0.5 * w});
    }
    if (!ok) continue;
    std::sort(doors.begin(), doors.end());
    return doors;
  }
  return {};
}

Vec2 UniformPoint(Rng& rng, const Layout& l, double margin) {
  return Vec2(rng.Uniform(margin, l.size.x() - margin), rng.Uniform(margin, l.size.y() - margin));
}

// One clutter item: a box (random yaw), a cylinder or a short wall; `kinds` weights them.
bool PlaceClutter(Rng& rng, Layout* l, double p_box, double p_cylinder) {
  for (int tries = 0; tries < 40; ++tries) {
    const double kind = rng.Uniform();
    const Vec2 c = UniformPoint(rng, *l, 2.0);
    if (kind < p_box) {
      const Vec2 size(rng.Uniform(1.0, 2.0), rng.Uniform(1.0, 2.0));
      const double yaw = rng.Uniform(-0.5 * kPi, 0.5 * kPi);
      if (!TryPlace(l, BoxShape(c, size, yaw), kGap, kBoundaryGap, true)) continue;
      BoxObstacle b;
      b.center = Eigen::Vector3d(c.x(), c.y(), 0.5 * kCeiling);
      b.size = Eigen::Vector3d(size.x(), size.y(), kCeiling);
      b.yaw = yaw;
      l->boxes.push_back(b);
      return true;
    }
    if (kind < p_box + p_cylinder) {
      const double r = rng.Uniform(0.5, 1.2);
      if (!TryPlace(l, DiscShape(c, r), kGap, kBoundaryGap, true)) continue;
      CylinderObstacle cyl;
      cyl.center = c;
      cyl.radius = r;
      l->cylinders.push_back(cyl);
      return true;
    }
    const double length = rng.Uniform(2.0, 6.0) * l->Scale();
    const double angle = rng.Uniform() < 0.7 ? 0.5 * kPi * static_cast<double>(rng.UniformInt(2)) : rng.Uniform(0, kPi);
    const Vec2 half = 0.5 * length * Vec2(std::cos(angle), std::sin(angle));
    if (!TryPlace(l, WallShape(c - half, c + half), kGap, kBoundaryGap, true)) continue;
    AddWall(l, c - half, c + half);
    ++l->short_walls;
    return true;
  }
  return false;
}

enum class PocketKind { kU, kV, kDeadEnd };

// A pocket across the straight route s -> g, its concave side facing s: a U (three walls), a V
// (two walls meeting at the route) or a dead-end corridor (a narrow, deep U). The back sits
// where a goal-seeking UAV stops well short of the goal's arrival radius, in either direction.
// With `clear_route`, nothing placed earlier comes near the straight route, so the pocket is the
// first (and only) thing a goal-seeking UAV meets on it.
bool PlacePocket(Rng& rng, Layout* l, const Vec2& s, const Vec2& g, PocketKind kind, bool clear_route) {
  const double length = (g - s).norm();
  if (clear_route) {
    const Shape route{{Capsule{s, g, 0.6}}, {}};
    for (const Shape& placed : l->shapes)
      if (Distance(route, placed) <= 0.0) return false;
  }
  const Vec2 u = (g - s) / length, n = Perp(u);
  const UavConfig uav;
  const double sc = l->Scale();
  for (int tries = 0; tries < 20; ++tries) {
    const double tilt = rng.Uniform(-0.3, 0.3);
    const Vec2 open_dir = Rotate(-u, tilt);  // from the back towards the opening
    const Vec2 across = Perp(open_dir);
    double width = 0, depth = 0, half_angle = 0, arm = 0;
    if (kind == PocketKind::kV) {
      half_angle = rng.Uniform(0.55, 0.85);  // 31-49 degrees
      arm = rng.Uniform(3.0, 5.0) * sc;
      depth = arm * std::cos(half_angle);
      width = 2 * arm * std::sin(half_angle);
    } else if (kind == PocketKind::kDeadEnd) {
      width = rng.Uniform(2.2, 3.0);
      depth = rng.Uniform(4.0, 5.5) * sc;
    } else {
      width = rng.Uniform(std::max(2.0, 3.0 * sc), 6.0 * sc);
      depth = rng.Uniform(std::max(1.2, 2.0 * sc), 5.0 * sc);
    }
    // Back at distance t from s: the opening >= 2 m from s; the back > r_goal + 1 m from g and from s.
    const double t_lo = std::max({depth + 2.0, uav.r_goal + 1.0, 0.3 * length});
    const double t_hi = std::min(length - uav.r_goal - 1.0, 0.7 * length);
    const double t_min = std::max(depth + 2.0, uav.r_goal + 1.0), t_max = length - uav.r_goal - 1.0;
    if (t_min > t_max) continue;
    const double t = t_lo <= t_hi ? rng.Uniform(t_lo, t_hi) : rng.Uniform(t_min, t_max);
    // Lateral position (along `across`) where the route crosses the plane `depth_from_back` in
    // front of `back`: the route must run inside the pocket from its opening to its back, so a
    // goal-seeking UAV enters through the opening and stops at the back, not at a side.
    auto route_lateral = [&](const Vec2& back, double depth_from_back) {
      const double tau = (depth_from_back - (s - back).dot(open_dir)) / u.dot(open_dir);
      return (s + tau * u - back).dot(across);
    };
    const double inner = 0.5 * width - 0.6;  // half width less the UAV radius and the wall
    Shape shape;
    std::vector<Wall> walls;
    if (kind == PocketKind::kV) {
      // The route meets an arm near the apex, from the inside.
      const Vec2 apex = s + t * u + rng.Uniform(-0.3, 0.3) * n;
      if (std::abs(route_lateral(apex, depth)) > inner) continue;
      const Vec2 e1 = apex + arm * Rotate(open_dir, half_angle), e2 = apex + arm * Rotate(open_dir, -half_angle);
      walls = {{e1, apex}, {apex, e2}};
      shape.hull = {apex, e1, e2};
    } else {
      // The route meets the back wall at most a fifth of the width off its centre.
      const Vec2 back = s + t * u + rng.Uniform(-0.2, 0.2) * width * n;
      if (std::abs(route_lateral(back, 0.0)) > inner || std::abs(route_lateral(back, depth)) > inner) continue;
      const Vec2 b1 = back + 0.5 * width * across, b2 = back - 0.5 * width * across;
      const Vec2 f1 = b1 + depth * open_dir, f2 = b2 + depth * open_dir;
      walls = {{b1, b2}, {f1, b1}, {f2, b2}};
      shape.hull = {b1, b2, f2, f1};
    }
    for (const Wall& w : walls) shape.parts.push_back(WallShape(w.from, w.to).parts.front());
    // Pockets keep off the routes already trapped (clutter_avoid), so each trap stays the first
    // thing on its route.
    if (!TryPlace(l, shape, kGap, kBoundaryGap, true)) continue;
    for (const Wall& w : walls) AddWall(l, w.from, w.to);
    return true;
  }
  return false;
}

// Like StraightLineTrapped below, on the layout's footprints before any JSON exists: is the
// straight route s -> g blocked, far enough from both ends that greedy flight stops short of
// the arrival radius either way?
bool LayoutBlocks(const Layout& l, const Vec2& s, const Vec2& g) {
  const double length = (g - s).norm(), r_goal = UavConfig{}.r_goal;
  double first = -1, last = -1;
  for (double t = 0; t <= length; t += 0.05) {
    const Vec2 p = s + (t / length) * (g - s);
    bool hit = false;
    for (const Shape& shape : l.shapes) hit = hit || Distance(shape, p) <= l.uav_radius + 0.05;
    if (!hit) continue;
    if (first < 0) first = t;
    last = t;
  }
  return first >= 0 && length - first > r_goal + 0.5 && last > r_goal + 0.5;
}

// Straight-line corridors of every route (forward), for clutter to keep out of.
void AvoidStraightRoutes(Layout* l, double radius) {
  for (const auto& p : l->pairs)
    for (std::size_t i = 0; i < p.starts.size(); ++i) l->clutter_avoid.push_back(Shape{{Capsule{p.starts[i], p.goals[i], radius}}, {}});
}

// ---------------------------------------------------------------------------------------------
// The families.

void BasicLayout(Rng& rng, Layout* l) {
  const double structure = rng.Uniform();
  const int axis = l->pair_axis.front() >= 0 ? l->pair_axis.front() : static_cast<int>(rng.UniformInt(2));
  const double length = l->size[axis], width = l->size[1 - axis];
  if (structure < 0.3) {
    // A long partition with one or two doors.
    for (int tries = 0; tries < 10; ++tries) {
      const int count = 1 + static_cast<int>(rng.UniformInt(2));
      const auto doors = Doors(rng, count, 1.6, 3.0, kBoundaryInset, width - kBoundaryInset);
      if (doors.empty()) continue;
      if (PlaceCrossWall(l, axis, rng.Uniform(0.35, 0.65) * length, doors)) {
        l->features.push_back(count == 1 ? "a partition with one door" : "a partition with two doors");
        break;
      }
    }
  } else if (structure < 0.5) {
    // A slalom: two partitions from opposite sides with their openings at opposite ends (maze_02).
    for (int tries = 0; tries < 10; ++tries) {
      const double g1 = rng.Uniform(0.2, 0.35) * width, g2 = rng.Uniform(0.2, 0.35) * width;
      const bool flip = rng.Uniform() < 0.5;
      const std::pair<double, double> open_hi{width - g1, width}, open_lo{0.0, g2};
      Layout trial = *l;
      if (PlaceCrossWall(&trial, axis, rng.Uniform(0.3, 0.42) * length, {flip ? open_lo : open_hi}) &&
          PlaceCrossWall(&trial, axis, rng.Uniform(0.58, 0.7) * length, {flip ? open_hi : open_lo})) {
        *l = std::move(trial);
        l->features.push_back("a slalom of two offset partitions");
        break;
      }
    }
  }
  const int items = ScaledCount(rng.Uniform(3.0, 7.0), *l, 3);
  int placed = 0;
  for (int i = 0; i < items; ++i) placed += PlaceClutter(rng, l, 0.4, 0.3) ? 1 : 0;
  COOPNAV_THROW_UNLESS(placed >= 2 || !l->features.empty(), "too little clutter placed");
}

// Every base pair gets a pocket across the straight route of one of its agents (so greedy
// flight fails on every variant), then a few more pockets on random routes, then clutter off
// the straight routes.
void LocalOptimaLayout(Rng& rng, Layout* l) {
  l->tau_eta = 0.75;
  l->tau_xi = 0.40;
  const int num_pairs = static_cast<int>(l->pairs.size());
  const int n = static_cast<int>(l->pairs.front().starts.size());
  const int pockets = std::max(num_pairs, static_cast<int>(std::lround(UniformIntIn(rng, 2, 4) * std::sqrt(std::max(1.0, l->CountScale())))));
  int u_count = 0, v_count = 0;
  auto pocket = [&](int b, int a, bool clear_route) {
    const PocketKind kind = rng.Uniform() < 0.6 ? PocketKind::kU : PocketKind::kV;
    const Vec2 s = l->pairs[b].starts[a], g = l->pairs[b].goals[a];
    if (!PlacePocket(rng, l, s, g, kind, clear_route)) return false;
    (kind == PocketKind::kU ? u_count : v_count)++;
    l->clutter_avoid.push_back(Shape{{Capsule{s, g, 0.6}}, {}});
    return true;
  };
  for (int b = 0; b < num_pairs; ++b) {
    const int first = static_cast<int>(rng.UniformInt(n));
    bool trapped = false;
    // Best: a pocket that is the first thing on the route. Many pairs in a small arena may not
    // leave a clear route; then a route already blocked by earlier pockets will do, or a pocket
    // behind other obstacles (greedy flight still stops on every variant; Attempt checks that
    // on the final file with StraightLineTrapped).
    for (int k = 0; k < n && !trapped; ++k) trapped = pocket(b, (first + k) % n, true);
    for (int k = 0; k < n && !trapped; ++k) trapped = LayoutBlocks(*l, l->pairs[b].starts[k], l->pairs[b].goals[k]);
    for (int k = 0; k < n && !trapped; ++k) trapped = pocket(b, (first + k) % n, false);
    COOPNAV_THROW_UNLESS(trapped, "no pocket fits across pair " << b + 1);
  }
  for (int extra = num_pairs; extra < pockets; ++extra)
    pocket(static_cast<int>(rng.UniformInt(num_pairs)), static_cast<int>(rng.UniformInt(n)), false);
  std::ostringstream f;
  f << u_count + v_count << " pockets (" << u_count << " U, " << v_count << " V) across the straight routes";
  l->features.push_back(f.str());
  AvoidStraightRoutes(l, 1.0);
  const int items = UniformIntIn(rng, 0, ScaledCount(3, *l, 0));
  for (int i = 0; i < items; ++i) PlaceClutter(rng, l, 0.6, 0.4);
}

// Long cross walls with doors, perpendicular to the common flight axis, cutting the arena into
// bands (maze_07); a little static clutter.
void DynamicStaticLayout(Rng& rng, Layout* l, int axis) {
  const double length = l->size[axis], width = l->size[1 - axis];
  const int count = std::clamp(static_cast<int>(std::lround(UniformIntIn(rng, 1, 3) * length / l->reference[axis])), 1, 6);
  int placed = 0;
  for (int w = 0; w < count; ++w) {
    for (int tries = 0; tries < 10; ++tries) {
      const double at = length * (w + 1.0) / (count + 1.0) + rng.Uniform(-0.05, 0.05) * length;
      std::vector<std::pair<double, double>> openings;
      const double style = rng.Uniform();
      if (style < 0.5) {
        openings = Doors(rng, 1 + static_cast<int>(rng.UniformInt(2)), 2.0, 4.0, kBoundaryInset, width - kBoundaryInset);
        if (openings.empty()) continue;
      } else if (style < 0.75) {
        // Two stubs from the boundary leave a wide opening in the middle.
        const double gap = rng.Uniform(0.3, 0.5) * width, c = rng.Uniform(0.4, 0.6) * width;
        openings = {{c - 0.5 * gap, c + 0.5 * gap}};
      } else {
        // A free-standing middle piece leaves two openings at the ends.
        const double piece = rng.Uniform(0.3, 0.5) * width, c = rng.Uniform(0.4, 0.6) * width;
        openings = {{0.0, c - 0.5 * piece}, {c + 0.5 * piece, width}};
      }
      if (PlaceCrossWall(l, axis, at, openings)) {
        ++placed;
        break;
      }
    }
  }
  COOPNAV_THROW_UNLESS(placed >= 1, "no cross wall fits");
  l->features.push_back(std::to_string(placed) + (placed == 1 ? " cross wall" : " cross walls") + " with doors");
  const int items = UniformIntIn(rng, 0, ScaledCount(2, *l, 0));
  for (int i = 0; i < items; ++i) PlaceClutter(rng, l, 0.6, 0.4);
}

// A mix like maze_mix: a partition with one narrow door, one pocket or dead end across a route,
// an open area kept free, one or two long single walls and a cylinder or two.
void TestStaticLayout(Rng& rng, Layout* l) {
  const int axis = l->pair_axis.front() >= 0 ? l->pair_axis.front() : static_cast<int>(rng.UniformInt(2));
  const double length = l->size[axis], width = l->size[1 - axis];
  bool door = false;
  for (int tries = 0; tries < 10 && !door; ++tries) {
    // From one side over 55-75 % of the width, the rest open; the narrow door in the walled part.
    const double covered = rng.Uniform(0.55, 0.75) * width;
    const bool from_low = rng.Uniform() < 0.5;
    auto doors = Doors(rng, 1, 1.4, 2.0, kBoundaryInset, covered);
    if (doors.empty()) continue;
    std::vector<std::pair<double, double>> openings;
    if (from_low) {
      openings = {doors.front(), {covered, width}};
    } else {
      openings = {{0.0, width - covered}, {width - doors.front().second, width - doors.front().first}};
    }
    door = PlaceCrossWall(l, axis, rng.Uniform(0.4, 0.65) * length, openings);
  }
  COOPNAV_THROW_UNLESS(door, "no narrow-door partition fits");
  l->features.push_back("a partition with a narrow door");

  // One pocket or dead end across some route.
  const int num_pairs = static_cast<int>(l->pairs.size()), n = static_cast<int>(l->pairs.front().starts.size());
  const PocketKind kind = rng.Uniform() < 0.5 ? PocketKind::kDeadEnd : (rng.Uniform() < 0.6 ? PocketKind::kU : PocketKind::kV);
  const int first = static_cast<int>(rng.UniformInt(num_pairs * n));
  bool pocket = false;
  for (int k = 0; k < num_pairs * n && !pocket; ++k) {
    const int r = (first + k) % (num_pairs * n);
    pocket = PlacePocket(rng, l, l->pairs[r / n].starts[r % n], l->pairs[r / n].goals[r % n], kind, false);
  }
  COOPNAV_THROW_UNLESS(pocket, "no pocket fits");
  l->features.push_back(kind == PocketKind::kDeadEnd ? "a dead end" : "a pocket");

  // An open area: a disc no later obstacle enters.
  const double radius = 0.15 * l->MinSide();
  for (int tries = 0; tries < 20; ++tries) {
    const Vec2 c = UniformPoint(rng, *l, radius);
    const Shape disc = DiscShape(c, radius);
    bool free = true;
    for (const Shape& s : l->shapes) free = free && Distance(disc, s) > 0.5;
    if (!free) continue;
    l->clutter_avoid.push_back(disc);
    l->features.push_back("an open area");
    break;
  }

  // One or two long single walls, free-standing or from the boundary.
  const int walls = UniformIntIn(rng, 1, 2);
  int placed = 0;
  for (int w = 0; w < walls; ++w) {
    for (int tries = 0; tries < 20; ++tries) {
      const int k = static_cast<int>(rng.UniformInt(2));  // the wall runs along axis k
      const double wall_length = rng.Uniform(8.0, 14.0) * l->Scale();
      Vec2 a, b;
      const bool attached = rng.Uniform() < 0.5;
      a[1 - k] = b[1 - k] = rng.Uniform(0.2, 0.8) * l->size[1 - k];
      if (attached) {
        const bool low = rng.Uniform() < 0.5;
        a[k] = low ? kBoundaryInset : l->size[k] - kBoundaryInset;
        b[k] = low ? wall_length : l->size[k] - wall_length;
      } else {
        a[k] = rng.Uniform(kBoundaryGap + 0.1, l->size[k] - kBoundaryGap - 0.1 - wall_length);
        b[k] = a[k] + wall_length;
      }
      if (!TryPlace(l, WallShape(a, b), kGap, attached ? -1.0 : kBoundaryGap, true)) continue;
      AddWall(l, a, b);
      ++placed;
      break;
    }
  }
  COOPNAV_THROW_UNLESS(placed >= 1, "no long wall fits");
  l->features.push_back(placed == 1 ? "a long wall" : "two long walls");
  const int cylinders = UniformIntIn(rng, 1, 2);
  for (int c = 0; c < cylinders; ++c) PlaceClutter(rng, l, 0.0, 1.0);
}

// Does the polyline `path` cross the segment a-b?
bool PathCrosses(const std::vector<Vec2>& path, const Vec2& a, const Vec2& b) {
  for (std::size_t i = 1; i < path.size(); ++i)
    if (SegmentSegmentDistance(path[i - 1], path[i], a, b) < 1e-9) return true;
  return false;
}

// Moving boxes sweeping across the A* paths of `scenario` (the static scene of `l`),
// perpendicular to the path where they cross it, clear of the bounds, the static obstacles, the
// other sweeps and every start and goal. Returns how many were placed.
int PlaceMoving(Rng& rng, Layout* l, const Scenario& scenario, int count) {
  const UavConfig uav;
  const OccupancyGrid grid(scenario, uav.takeoff_z, l->uav_radius);
  std::vector<std::vector<Vec2>> paths;
  for (const auto& p : scenario.pairs)
    for (std::size_t i = 0; i < p.starts.size(); ++i) {
      const auto path = grid.ShortestPath(p.starts[i], p.goals[i]);
      COOPNAV_DEMAND(path.has_value());  // ParseScenario checked it
      paths.push_back(path->points);
    }
  const std::vector<Vec2> points = l->Points();
  std::vector<Shape> sweeps;
  for (int m = 0; m < count; ++m) {
    for (int tries = 0; tries < 40; ++tries) {
      const std::vector<Vec2>& path = paths[rng.UniformInt(paths.size())];
      if (path.size() < 20) continue;
      const int i = static_cast<int>(rng.Uniform(0.2, 0.8) * (path.size() - 1));
      const Vec2 dir = path[std::min(path.size() - 1, static_cast<std::size_t>(i + 5))] - path[std::max(0, i - 5)];
      if (dir.norm() < 1e-6) continue;
      const Vec2 across = Perp(dir.normalized());
      const double size = rng.Uniform(1.0, 1.5);
      const double half = 0.5 * size, reach = half * std::sqrt(2.0);
      const double sweep = rng.Uniform(std::min(6.0, 0.4 * l->MinSide()), std::min(14.0, 0.6 * l->MinSide()));
      const double offset = rng.Uniform(-0.25, 0.25) * sweep;
      const Vec2 from = path[i] + (offset - 0.5 * sweep) * across, to = path[i] + (offset + 0.5 * sweep) * across;
      bool ok = true;
      for (const Vec2& e : {from, to})
        ok = ok && e.x() - half > 0.2 && e.y() - half > 0.2 && l->size.x() - e.x() - half > 0.2 && l->size.y() - e.y() - half > 0.2;
      const Shape footprint{{Capsule{from, to, reach}}, {}};
      for (const Vec2& p : points) ok = ok && Distance(footprint, p) > l->uav_radius + 0.5;
      for (const Shape& s : l->shapes) ok = ok && Distance(footprint, s) > 0.3;
      for (const Shape& s : sweeps) ok = ok && Distance(footprint, s) > 0.5;
      if (!ok || !PathCrosses(path, from, to)) continue;
      sweeps.push_back(footprint);
      MovingObstacle mo;
      mo.size = Eigen::Vector3d(size, size, kCeiling);
      mo.from = Eigen::Vector3d(from.x(), from.y(), 0.5 * kCeiling);
      mo.to = Eigen::Vector3d(to.x(), to.y(), 0.5 * kCeiling);
      mo.speed = rng.Uniform(1.0, 2.0);
      l->moving.push_back(mo);
      break;
    }
  }
  return static_cast<int>(l->moving.size());
}

// ---------------------------------------------------------------------------------------------
// JSON.

double Round(double x, double per_unit = 100.0) {
  // Multiply then divide: x / 0.01 * 0.01 would print 7.8500000000000005.
  const double r = std::round(x * per_unit) / per_unit;
  return r == 0.0 ? 0.0 : r;  // no "-0.0" in the file
}
OrderedJson J2(const Vec2& v) { return OrderedJson::array({Round(v.x()), Round(v.y())}); }
OrderedJson J3(const Eigen::Vector3d& v) { return OrderedJson::array({Round(v.x()), Round(v.y()), Round(v.z())}); }

std::string OptionsText(const GeneratorOptions& o) {
  std::ostringstream s;
  s << o.size.x() << " x " << o.size.y() << " m, " << o.agents << (o.agents == 1 ? " agent, " : " agents, ") << o.pairs
    << (o.pairs == 1 ? " base pair" : " base pairs");
  return s.str();
}

std::string ScenarioName(ScenarioType type, std::uint64_t seed, const GeneratorOptions& o) {
  std::ostringstream s;
  s << "gen_" << ToString(type) << "_" << seed;
  // Non-default options are part of the name, so differently-sized mazes of one seed differ.
  if (o.size != FamilySize(type)) s << "_" << o.size.x() << "x" << o.size.y();
  if (o.agents != GeneratorOptions{}.agents) s << "_a" << o.agents;
  if (o.pairs != GeneratorOptions{}.pairs) s << "_p" << o.pairs;
  return s.str();
}

std::string LayoutJson(const Layout& l, ScenarioType type, std::uint64_t seed, const GeneratorOptions& o, int attempt) {
  OrderedJson j;
  j["name"] = ScenarioName(type, seed, o);
  j["type"] = ToString(type);
  std::ostringstream d;
  d << "Generated " << ToString(type) << " maze (GenerateScenario seed " << seed << ", " << OptionsText(o)
    << ", attempt " << attempt << "):";
  std::vector<std::string> parts = l.features;
  auto count = [&](std::size_t k, const char* one, const char* many) {
    if (k > 0) parts.push_back(std::to_string(k) + " " + (k == 1 ? one : many));
  };
  count(static_cast<std::size_t>(l.short_walls), "short wall", "short walls");
  count(l.boxes.size(), "box", "boxes");
  count(l.cylinders.size(), "cylinder", "cylinders");
  count(l.moving.size(), "moving box", "moving boxes");
  for (std::size_t i = 0; i < parts.size(); ++i) d << (i == 0 ? " " : ", ") << parts[i];
  d << ".";
  j["description"] = d.str();
  j["bounds"] = {{"min", OrderedJson::array({0.0, 0.0, 0.0})}, {"max", OrderedJson::array({Round(l.size.x()), Round(l.size.y()), kCeiling})}};
  j["max_steps"] = l.max_steps;
  j["curriculum"] = {{"tau_eta", l.tau_eta}, {"tau_xi", l.tau_xi}};
  OrderedJson obstacles = OrderedJson::array();
  for (const Wall& w : l.walls) obstacles.push_back({{"wall", {{"from", J2(w.from)}, {"to", J2(w.to)}, {"thickness", kWallThickness}}}});
  for (const BoxObstacle& b : l.boxes)
    obstacles.push_back({{"box", {{"center", J3(b.center)}, {"size", J3(b.size)}, {"yaw", Round(b.yaw, 1000.0)}}}});
  for (const CylinderObstacle& c : l.cylinders) obstacles.push_back({{"cylinder", {{"center", J2(c.center)}, {"radius", Round(c.radius)}}}});
  j["obstacles"] = obstacles;
  if (!l.moving.empty()) {
    OrderedJson moving = OrderedJson::array();
    for (const MovingObstacle& m : l.moving)
      moving.push_back({{"size", J3(m.size)}, {"from", J3(m.from)}, {"to", J3(m.to)}, {"speed", Round(m.speed)}});
    j["moving_obstacles"] = moving;
  }
  OrderedJson pairs = OrderedJson::array();
  for (const StartGoalPair& p : l.pairs) {
    OrderedJson starts = OrderedJson::array(), goals = OrderedJson::array();
    for (const Vec2& s : p.starts) starts.push_back(J2(s));
    for (const Vec2& g : p.goals) goals.push_back(J2(g));
    pairs.push_back({{"id", p.id}, {"starts", starts}, {"goals", goals}});
  }
  j["pairs"] = pairs;
  return j.dump(2) + "\n";
}

// ---------------------------------------------------------------------------------------------
// Checks beyond ParseScenario.

// The straight segment a -> b at flight altitude is blocked for a UAV of `radius`, and a
// goal-seeking UAV stopped at the block would be outside the arrival radius flying either way.
bool StraightLineTrapped(const Scenario& s, const Vec2& a, const Vec2& b, double radius) {
  const UavConfig uav;
  const detail::CrossSection section(s, uav.takeoff_z);  // StaticDistance2D's, built once
  const double length = (b - a).norm();
  double first = -1, last = -1;
  for (double t = 0; t <= length; t += 0.05) {
    if (section.Distance(a + (t / length) * (b - a)) > radius) continue;
    if (first < 0) first = t;
    last = t;
  }
  return first >= 0 && length - first > uav.r_goal + 0.5 && last > uav.r_goal + 0.5;
}

// The shortest arena side each family's recipe fits in (pockets must sit between a start and the
// goal's 2 m arrival radius; the test mix needs room for all its pieces). Measured: at these
// sizes every seed tried generated within the attempt budget.
double MinSide(ScenarioType type) {
  switch (type) {
    case ScenarioType::kBasic: return 10.0;
    case ScenarioType::kLocalOptima: return 12.0;
    case ScenarioType::kDynamic: return 12.0;
    case ScenarioType::kTest: return 16.0;
  }
  return 10.0;
}

void CheckOptions(ScenarioType type, const GeneratorOptions& o) {
  COOPNAV_THROW_UNLESS(std::isfinite(o.size.x()) && std::isfinite(o.size.y()) && o.size.minCoeff() >= 10.0 && o.size.maxCoeff() <= 200.0,
                       "generator options: size " << o.size.x() << " x " << o.size.y() << " m is out of range (each side 10..200 m)");
  COOPNAV_THROW_UNLESS(o.agents >= 1 && o.agents <= 8, "generator options: agents " << o.agents << " is out of range (1..8)");
  COOPNAV_THROW_UNLESS(o.pairs >= 1 && o.pairs <= 16, "generator options: pairs " << o.pairs << " is out of range (1..16)");
  COOPNAV_THROW_UNLESS(std::isfinite(o.uav_radius) && o.uav_radius >= 0.05 && o.uav_radius <= 0.5,
                       "generator options: uav_radius " << o.uav_radius << " m is out of range (0.05..0.5)");
  COOPNAV_THROW_UNLESS(o.size.minCoeff() >= MinSide(type), "generator options: size " << o.size.x() << " x " << o.size.y()
                       << " m is too small for a " << ToString(type) << " maze (each side at least " << MinSide(type) << " m)");
  const double room = o.size.minCoeff() - 2 * kLateralMargin;
  COOPNAV_THROW_UNLESS((o.agents - 1) * kMinAgentSpacing <= room,
                       "generator options: size " << o.size.x() << " x " << o.size.y() << " m is too small for " << o.agents
                       << " agents (they stand " << kMinAgentSpacing << " m apart, " << kLateralMargin
                       << " m from the side edges: the shorter side needs "
                       << (o.agents - 1) * kMinAgentSpacing + 2 * kLateralMargin << " m)");
}

// One attempt: a layout from `rng`, its JSON, validated. nullopt (with `why`) if it fails a check.
std::optional<std::pair<std::string, Scenario>> Attempt(ScenarioType type, std::uint64_t seed, const GeneratorOptions& o,
                                                        int attempt, Rng rng, std::string* why) {
  const std::string source = GeneratedScenarioName(type, seed);
  Rng pair_rng = rng.Fork(1), static_rng = rng.Fork(2), moving_rng = rng.Fork(3);
  Layout l;
  l.size = o.size;
  l.reference = FamilySize(type);
  l.uav_radius = o.uav_radius;
  // Long arenas get longer horizons: twice the diagonal at full horizontal speed, in hundreds.
  const SimConfig sim;
  const double steps = 2.0 * o.size.norm() / (sim.uav.v_max_xy * sim.dt);
  const int base_steps = type == ScenarioType::kDynamic ? 700 : type == ScenarioType::kTest ? 600 : 500;
  // The family's own arena keeps the built-in horizon (maze_07: 700 steps at 60 x 40 m).
  l.max_steps = o.size == FamilySize(type) ? base_steps : std::max(base_steps, 100 * static_cast<int>(std::ceil(steps / 100.0)));
  try {
    const int main_axis = type == ScenarioType::kDynamic ? static_cast<int>(pair_rng.UniformInt(2)) : -1;
    MakePairs(pair_rng, &l, o.pairs, o.agents, main_axis);
    switch (type) {
      case ScenarioType::kBasic: BasicLayout(static_rng, &l); break;
      case ScenarioType::kLocalOptima: LocalOptimaLayout(static_rng, &l); break;
      case ScenarioType::kDynamic: DynamicStaticLayout(static_rng, &l, main_axis); break;
      case ScenarioType::kTest: TestStaticLayout(static_rng, &l); break;
    }
    std::string json = LayoutJson(l, type, seed, o, attempt);
    Scenario s = ParseScenario(json, source, o.uav_radius);
    if (type == ScenarioType::kDynamic || type == ScenarioType::kTest) {
      const int wanted = type == ScenarioType::kDynamic ? UniformIntIn(moving_rng, 2, 4) : UniformIntIn(moving_rng, 1, 2);
      const int placed = PlaceMoving(moving_rng, &l, s, wanted);
      COOPNAV_THROW_UNLESS(placed >= (type == ScenarioType::kDynamic ? 2 : 1), "only " << placed << " moving boxes fit");
      json = LayoutJson(l, type, seed, o, attempt);
      s = ParseScenario(json, source, o.uav_radius);
    }
    if (type == ScenarioType::kLocalOptima) {
      for (const StartGoalPair& p : s.pairs) {
        bool trapped = false;
        for (std::size_t i = 0; i < p.starts.size() && !trapped; ++i) trapped = StraightLineTrapped(s, p.starts[i], p.goals[i], o.uav_radius);
        COOPNAV_THROW_UNLESS(trapped, "no straight route of pair " << p.id << " is blocked");
      }
    }
    return std::make_pair(std::move(json), std::move(s));
  } catch (const InternalError&) {
    throw;
  } catch (const Error& e) {
    *why = e.what();
    return std::nullopt;
  }
}

std::pair<std::string, Scenario> Generate(ScenarioType type, std::uint64_t seed, GeneratorOptions options) {
  if (options.size == Eigen::Vector2d::Zero()) options.size = FamilySize(type);
  CheckOptions(type, options);
  // One stream per type, one child per attempt: attempt k is the same wherever it runs.
  Rng attempts = Rng(seed).Fork(static_cast<std::uint64_t>(type) + 1);
  std::string why;
  for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
    auto result = Attempt(type, seed, options, attempt, attempts.Fork(static_cast<std::uint64_t>(attempt)), &why);
    if (result) return std::move(*result);
  }
  COOPNAV_THROW("GenerateScenario: no valid " << ToString(type) << " layout for seed " << seed << " (" << OptionsText(options)
                << ") within " << kMaxAttempts << " attempts; last problem: " << why);
}

}  // namespace

Scenario GenerateScenario(ScenarioType type, std::uint64_t seed, const GeneratorOptions& options) {
  return Generate(type, seed, options).second;
}

std::string GenerateScenarioJson(ScenarioType type, std::uint64_t seed, const GeneratorOptions& options) {
  return Generate(type, seed, options).first;
}

Eigen::Vector2d FamilySize(ScenarioType type) {
  switch (type) {
    case ScenarioType::kBasic:
    case ScenarioType::kLocalOptima: return Eigen::Vector2d(20.0, 20.0);
    case ScenarioType::kDynamic: return Eigen::Vector2d(60.0, 40.0);
    case ScenarioType::kTest: return Eigen::Vector2d(30.0, 30.0);
  }
  return Eigen::Vector2d(30.0, 30.0);
}

ScenarioType ParseScenarioType(const std::string& text) {
  for (ScenarioType t : {ScenarioType::kBasic, ScenarioType::kLocalOptima, ScenarioType::kDynamic, ScenarioType::kTest})
    if (text == ToString(t)) return t;
  COOPNAV_THROW("unknown scenario type \"" << text << "\" (expected basic, local_optima, dynamic or test)");
}

}  // namespace coopnav
