#include "coopnav/env/render.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "coopnav/core/error.hpp"
#include "coopnav/env/config.hpp"
#include "coopnav/env/planning.hpp"
#include "env/geometry2d.hpp"

namespace coopnav {
namespace {

const char* kAgentColours[] = {"#e6a800", "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf"};

const char* Colour(int i) { return kAgentColours[i % 8]; }

}  // namespace

std::string RenderScenarioSvg(const Scenario& s, const SvgOptions& o) {
  const double k = o.pixels_per_metre;
  const Eigen::Vector3d ext = s.bounds_max - s.bounds_min;
  const double margin = 20;
  const double title_h = o.title.empty() ? 0 : 24;
  const double map_w = ext.x() * k, map_h = ext.y() * k;
  const double profile_h = (o.height_profile && !o.trajectories.empty()) ? 160 : 0;
  const double width = map_w + 2 * margin, height = map_h + 2 * margin + title_h + (profile_h > 0 ? profile_h + margin : 0);
  // World (x, y) -> SVG pixels; y grows upwards in the world and downwards in SVG.
  auto px = [&](double x) { return margin + (x - s.bounds_min.x()) * k; };
  auto py = [&](double y) { return title_h + margin + (s.bounds_max.y() - y) * k; };
  std::ostringstream svg;
  svg.setf(std::ios::fixed);
  svg.precision(2);
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height << "\" viewBox=\"0 0 "
      << width << " " << height << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  svg << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  if (!o.title.empty()) svg << "<text x=\"" << margin << "\" y=\"18\" font-size=\"15\">" << o.title << "</text>\n";
  svg << "<rect x=\"" << px(s.bounds_min.x()) << "\" y=\"" << py(s.bounds_max.y()) << "\" width=\"" << map_w
      << "\" height=\"" << map_h << "\" fill=\"#fafafa\" stroke=\"black\" stroke-width=\"2\"/>\n";
  // Grid every 5 m.
  for (double x = std::ceil(s.bounds_min.x() / 5) * 5; x <= s.bounds_max.x(); x += 5)
    svg << "<line x1=\"" << px(x) << "\" y1=\"" << py(s.bounds_min.y()) << "\" x2=\"" << px(x) << "\" y2=\"" << py(s.bounds_max.y())
        << "\" stroke=\"#e0e0e0\"/>\n";
  for (double y = std::ceil(s.bounds_min.y() / 5) * 5; y <= s.bounds_max.y(); y += 5)
    svg << "<line x1=\"" << px(s.bounds_min.x()) << "\" y1=\"" << py(y) << "\" x2=\"" << px(s.bounds_max.x()) << "\" y2=\"" << py(y)
        << "\" stroke=\"#e0e0e0\"/>\n";
  for (const auto& b : s.boxes) {
    const detail::Rect2 r = detail::RectOf(b);
    svg << "<polygon fill=\"#555\" points=\"";
    for (int c = 0; c < 4; ++c) {
      const double lx = (c == 0 || c == 3 ? -1 : 1) * r.half.x(), ly = (c < 2 ? -1 : 1) * r.half.y();
      svg << px(r.center.x() + r.c * lx - r.s * ly) << "," << py(r.center.y() + r.s * lx + r.c * ly) << " ";
    }
    svg << "\"/>\n";
  }
  for (const auto& c : s.cylinders)
    svg << "<circle cx=\"" << px(c.center.x()) << "\" cy=\"" << py(c.center.y()) << "\" r=\"" << c.radius * k << "\" fill=\"#555\"/>\n";
  for (std::size_t m = 0; m < s.moving.size(); ++m) {
    const auto& mo = s.moving[m];
    svg << "<line x1=\"" << px(mo.from.x()) << "\" y1=\"" << py(mo.from.y()) << "\" x2=\"" << px(mo.to.x()) << "\" y2=\""
        << py(mo.to.y()) << "\" stroke=\"red\" stroke-dasharray=\"6,4\"/>\n";
    const Eigen::Vector3d c = m < o.moving_centers.size() ? o.moving_centers[m] : 0.5 * (mo.from + mo.to);
    svg << "<rect x=\"" << px(c.x() - 0.5 * mo.size.x()) << "\" y=\"" << py(c.y() + 0.5 * mo.size.y()) << "\" width=\""
        << mo.size.x() * k << "\" height=\"" << mo.size.y() * k << "\" fill=\"none\" stroke=\"red\" stroke-width=\"2\"/>\n";
  }
  // Start-goal pairs and their A* paths.
  const std::vector<PairVariant> variants = s.Variants();
  const OccupancyGrid grid(s, UavConfig().takeoff_z, o.uav_radius);
  for (std::size_t v = 0; v < variants.size(); ++v) {
    const bool drawn = o.variant >= 0 ? static_cast<int>(v) == o.variant : v % 4 == 0;
    if (!drawn) continue;
    const PairVariant& pv = variants[v];
    for (std::size_t i = 0; i < pv.starts.size(); ++i) {
      const Eigen::Vector2d a = pv.starts[i], g = pv.goals[i];
      if (o.astar_paths) {
        if (const auto path = grid.ShortestPath(a, g)) {
          svg << "<polyline fill=\"none\" stroke=\"" << Colour(static_cast<int>(i)) << "\" stroke-opacity=\"0.35\" stroke-width=\"2\" points=\"";
          for (const auto& p : path->points) svg << px(p.x()) << "," << py(p.y()) << " ";
          svg << "\"/>\n";
        }
      }
      svg << "<circle cx=\"" << px(a.x()) << "\" cy=\"" << py(a.y()) << "\" r=\"6\" fill=\"#7b2cbf\"/>\n";
      svg << "<circle cx=\"" << px(g.x()) << "\" cy=\"" << py(g.y()) << "\" r=\"6\" fill=\"#2a9d38\"/>\n";
      svg << "<text x=\"" << px(a.x()) + 8 << "\" y=\"" << py(a.y()) - 6 << "\">" << pv.id << " A" << i << "</text>\n";
      svg << "<text x=\"" << px(g.x()) + 8 << "\" y=\"" << py(g.y()) - 6 << "\">goal A" << i << "</text>\n";
    }
  }
  for (std::size_t i = 0; i < o.trajectories.size(); ++i) {
    const auto& t = o.trajectories[i];
    if (t.empty()) continue;
    svg << "<polyline fill=\"none\" stroke=\"" << Colour(static_cast<int>(i)) << "\" stroke-width=\"2.5\" points=\"";
    for (const auto& p : t) svg << px(p.x()) << "," << py(p.y()) << " ";
    svg << "\"/>\n";
    svg << "<circle cx=\"" << px(t.back().x()) << "\" cy=\"" << py(t.back().y()) << "\" r=\"4\" fill=\"#888\"/>\n";
  }
  if (profile_h > 0) {
    std::size_t steps = 1;
    for (const auto& t : o.trajectories) steps = std::max(steps, t.size());
    const double top = title_h + 2 * margin + map_h, z_max = s.bounds_max.z();
    svg << "<rect x=\"" << margin << "\" y=\"" << top << "\" width=\"" << map_w << "\" height=\"" << profile_h
        << "\" fill=\"#fafafa\" stroke=\"black\"/>\n";
    svg << "<text x=\"" << margin + 4 << "\" y=\"" << top + 14 << "\">height (0.." << z_max << " m) vs step (0.." << steps - 1
        << ")</text>\n";
    for (std::size_t i = 0; i < o.trajectories.size(); ++i) {
      svg << "<polyline fill=\"none\" stroke=\"" << Colour(static_cast<int>(i)) << "\" stroke-width=\"1.5\" points=\"";
      const auto& t = o.trajectories[i];
      for (std::size_t j = 0; j < t.size(); ++j) {
        svg << margin + map_w * j / std::max<std::size_t>(1, steps - 1) << "," << top + profile_h * (1 - t[j].z() / z_max) << " ";
      }
      svg << "\"/>\n";
    }
  }
  svg << "</svg>\n";
  return svg.str();
}

RgbImage RenderTopView(const WorldModel& model, const WorldState& state, double pixels_per_metre) {
  COOPNAV_THROW_UNLESS(pixels_per_metre > 0 && pixels_per_metre <= 100,
                       "render: pixels_per_metre must be in (0, 100], got " << pixels_per_metre);
  const Scenario& s = model.scenario();
  const SimConfig& sim = model.config();
  const double x0 = s.bounds_min.x(), y0 = s.bounds_min.y();
  const int w = std::max(1, static_cast<int>(std::ceil((s.bounds_max.x() - x0) * pixels_per_metre)));
  const int h = std::max(1, static_cast<int>(std::ceil((s.bounds_max.y() - y0) * pixels_per_metre)));
  COOPNAV_THROW_UNLESS(static_cast<long>(w) * h <= 16'000'000, "render: image of " << w << " x " << h << " pixels is too large");
  RgbImage image;
  image.width = w;
  image.height = h;
  image.rgb.resize(static_cast<std::size_t>(w) * h * 3);
  std::uint8_t* px = image.rgb.data();
  // The centre of pixel (col, row) in metres.
  auto centre = [&](int col, int row) {
    return Eigen::Vector2d(x0 + (col + 0.5) / pixels_per_metre, y0 + (h - 1 - row + 0.5) / pixels_per_metre);
  };
  auto paint = [&](int col, int row, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    std::uint8_t* p = px + (static_cast<std::size_t>(row) * w + col) * 3;
    p[0] = r, p[1] = g, p[2] = b;
  };
  for (int row = 0; row < h; ++row)
    for (int col = 0; col < w; ++col) {
      const bool blocked = StaticDistance2D(s, centre(col, row), sim.uav.takeoff_z) < 0.0;
      const std::uint8_t v = blocked ? 60 : 245;
      paint(col, row, v, v, v);
    }
  if (!state.started) return image;
  // Everything else is drawn inside its own bounding box of pixels.
  auto fill = [&](const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, auto inside, std::uint8_t r, std::uint8_t g,
                  std::uint8_t b) {
    const int c0 = std::max(0, static_cast<int>(std::floor((lo.x() - x0) * pixels_per_metre)));
    const int c1 = std::min(w - 1, static_cast<int>(std::ceil((hi.x() - x0) * pixels_per_metre)));
    const int r0 = std::max(0, h - 1 - static_cast<int>(std::ceil((hi.y() - y0) * pixels_per_metre)));
    const int r1 = std::min(h - 1, h - 1 - static_cast<int>(std::floor((lo.y() - y0) * pixels_per_metre)));
    for (int row = r0; row <= r1; ++row)
      for (int col = c0; col <= c1; ++col)
        if (inside(centre(col, row))) paint(col, row, r, g, b);
  };
  for (std::size_t m = 0; m < s.moving.size() && m < state.moving_center.size(); ++m) {
    const Eigen::Vector2d c = state.moving_center[m].head<2>(), half = s.moving[m].size.head<2>() / 2;
    fill(c - half, c + half, [](const Eigen::Vector2d&) { return true; }, 230, 140, 20);
  }
  const double ring = std::max(0.15, 1.5 / pixels_per_metre);
  for (int i = 0; i < state.num_agents(); ++i) {
    const Eigen::Vector2d g = state.goal[i].head<2>();
    const double r_goal = sim.uav.r_goal;
    fill(g.array() - r_goal, g.array() + r_goal,
         [&](const Eigen::Vector2d& p) { return std::abs((p - g).norm() - r_goal) < ring; }, 40, 160, 60);
  }
  for (int i = 0; i < state.num_agents(); ++i) {
    const Eigen::Vector2d p = state.position[i].head<2>();
    const double r = std::max(sim.uav.radius, 1.0 / pixels_per_metre);
    bool hit = false;
    for (char c : state.collided[i]) hit = hit || c != 0;
    fill(p.array() - r, p.array() + r, [&](const Eigen::Vector2d& q) { return (q - p).norm() <= r; },
         hit ? 220 : 30, hit ? 30 : 90, hit ? 30 : 220);
  }
  return image;
}

}  // namespace coopnav
