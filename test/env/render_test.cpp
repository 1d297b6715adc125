// RenderTopView, the raster top view of one moment of an episode (the Python environments' render()).
#include <catch2/catch.hpp>

#include <array>
#include <cstdint>

#include "coopnav/core/error.hpp"
#include "coopnav/env/render.hpp"
#include "coopnav/env/world.hpp"
#include "test_scenes.hpp"

using namespace coopnav;

namespace {
using Rgb = std::array<int, 3>;
// The colour of the pixel whose centre is nearest to (x, y) metres.
Rgb PixelAt(const RgbImage& image, double x, double y, double pixels_per_metre) {
  const int col = static_cast<int>(x * pixels_per_metre);
  const int row = image.height - 1 - static_cast<int>(y * pixels_per_metre);
  const std::uint8_t* p = image.rgb.data() + (static_cast<std::size_t>(row) * image.width + col) * 3;
  return {p[0], p[1], p[2]};
}
}  // namespace

TEST_CASE("RenderTopView draws obstacles, goals and UAVs where they are, north up", "[env][render]") {
  // A 2 m box in the lower left quarter; the agent flies from (2, 10) to (18, 10).
  const WorldModel model(coopnav::test::Arena(R"({"box":{"center":[5,4,1.5],"size":[2,2,3]}})",
                                              coopnav::test::kOneAgentPair),
                         SimConfig{});
  WorldState state = model.MakeState();
  const RgbImage before = RenderTopView(model, state, 10.0);
  CHECK(before.width == 200);
  CHECK(before.height == 200);
  CHECK(before.rgb.size() == 200u * 200u * 3u);
  const Rgb wall{60, 60, 60}, free{245, 245, 245}, uav{30, 90, 220}, goal{40, 160, 60};
  CHECK(PixelAt(before, 5.0, 4.0, 10.0) == wall);
  CHECK(PixelAt(before, 5.0, 16.0, 10.0) == free);  // the mirror image in y is free: north is up
  CHECK(PixelAt(before, 2.0, 10.0, 10.0) == free);  // nothing but the map before the first Reset
  model.Reset(1, 0, &state);
  const RgbImage image = RenderTopView(model, state, 10.0);
  CHECK(PixelAt(image, 2.0, 10.0, 10.0) == uav);
  CHECK(PixelAt(image, 18.0 - SimConfig{}.uav.r_goal, 10.0, 10.0) == goal);  // the ring of radius r_goal
  CHECK(PixelAt(image, 18.0, 10.0, 10.0) == free);                            // inside the ring
  CHECK(PixelAt(image, 5.0, 4.0, 10.0) == wall);
  // The scale sets the size; a bad scale or a huge image is an error.
  CHECK(RenderTopView(model, state, 2.5).width == 50);
  CHECK_THROWS_WITH(RenderTopView(model, state, 0.0), Catch::Contains("pixels_per_metre"));
  CHECK_THROWS_WITH(RenderTopView(model, state, 101.0), Catch::Contains("pixels_per_metre"));
}
