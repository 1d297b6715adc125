#include <catch2/catch.hpp>

#include <cmath>

#include "coopnav/core/rng.hpp"
#include "coopnav/env/lidar.hpp"
#include "coopnav/env/world.hpp"
#include "test_scenes.hpp"

using namespace coopnav;
using coopnav::test::Arena;

namespace {
constexpr double kPi = 3.14159265358979323846;
}

TEST_CASE("CastRays returns hand-computed ranges to a wall and the boundary", "[env][lidar]") {
  // Agent at (10, 10); a wall face at x = 13.9 (wall centred on x = 14, 0.2 thick).
  const Scenario sc = Arena(R"({"wall":{"from":[14,2],"to":[14,18]}})", R"({"starts":[[10,10]],"goals":[[2,2]]})");
  const RayCaster caster(sc, LidarConfig{});
  std::vector<float> r(500);
  const std::vector<Eigen::Vector3d> agents = {Eigen::Vector3d(10, 10, 1.8)};
  caster.CastRays(Eigen::Vector3d(10, 10, 1.9), 0, DynamicScene{&agents, 0.3, nullptr}, r.data());
  CHECK(r[0] == Approx(3.9).margin(1e-5));                        // +x: the wall
  CHECK(r[125] == Approx(10.0).margin(1e-4));                     // +y (90 deg): boundary at y = 20
  CHECK(r[250] == Approx(10.0).margin(1e-4));                     // -x: boundary at x = 0
  CHECK(r[20] == Approx(3.9 / std::cos(2 * kPi * 20 / 500)).margin(1e-4));  // 14.4 deg: slanted hit
  // Sectors: sector 0 (0..45 deg) min is 3.9 -> 0.325; sector 2 (90..135) min is 10 -> 0.8333.
  std::vector<float> sectors(8);
  caster.Sectors(r.data(), sectors.data());
  CHECK(sectors[0] == Approx(3.9 / 12).margin(1e-5));
  CHECK(sectors[2] == Approx(10.0 / 12).margin(1e-4));
}

TEST_CASE("Rays beyond range read 1 and never hit the UAV itself", "[env][lidar]") {
  const Scenario sc = ParseScenario(
      R"({"name":"big","type":"basic","bounds":{"min":[0,0,0],"max":[100,100,3]},"pairs":[{"starts":[[50,50]],"goals":[[60,60]]}]})", "big.json");
  const RayCaster caster(sc, LidarConfig{});
  std::vector<float> r(500), sectors(8);
  const std::vector<Eigen::Vector3d> agents = {Eigen::Vector3d(50, 50, 1.8)};
  caster.CastRays(Eigen::Vector3d(50, 50, 1.9), 0, DynamicScene{&agents, 0.3, nullptr}, r.data());
  caster.Sectors(r.data(), sectors.data());
  for (float s : sectors) CHECK(s == 1.0f);
}

TEST_CASE("Sector k covers angles from 45k up to 45(k+1) degrees", "[env][lidar]") {
  const Scenario sc = Arena("", R"({"starts":[[10,10]],"goals":[[2,2]]})");
  const RayCaster caster(sc, LidarConfig{});
  // 500 rays: ray 62 is at 44.64 deg (sector 0), ray 63 at 45.36 deg (sector 1).
  CHECK(caster.SectorBegin(0) == 0);
  CHECK(caster.SectorBegin(1) == 63);
  CHECK(caster.SectorBegin(4) == 250);
  CHECK(caster.SectorBegin(8) == 500);
}

TEST_CASE("Other UAVs are seen as spheres cut by the scan plane", "[env][lidar]") {
  const Scenario sc = Arena("", R"({"starts":[[5,10],[9,10]],"goals":[[2,2],[18,18]]})");
  const RayCaster caster(sc, LidarConfig{});
  std::vector<float> r(500);
  // Other UAV 4 m ahead at the same height: scan plane 0.1 m above its centre, so the circle
  // radius is sqrt(0.09 - 0.01) = 0.2828 and the hit is at 4 - 0.2828.
  const std::vector<Eigen::Vector3d> agents = {Eigen::Vector3d(5, 10, 1.8), Eigen::Vector3d(9, 10, 1.8)};
  caster.CastRays(Eigen::Vector3d(5, 10, 1.9), 0, DynamicScene{&agents, 0.3, nullptr}, r.data());
  CHECK(r[0] == Approx(4.0 - std::sqrt(0.08)).margin(1e-5));
}

TEST_CASE("CastRays agrees with the brute-force oracle on random poses", "[env][lidar][oracle]") {
  Rng rng(2024);
  int checked = 0;
  for (const std::string name : {"maze_03", "maze_05", "maze_07", "maze_mix"}) {
    const Scenario sc = LoadScenario(name);
    const RayCaster caster(sc, LidarConfig{});
    std::vector<Eigen::Vector3d> moving;
    for (const auto& m : sc.moving) moving.push_back(m.from + rng.Uniform() * (m.to - m.from));
    std::vector<float> r(500);
    for (int trial = 0; trial < 40; ++trial) {
      const Eigen::Vector3d me(rng.Uniform(sc.bounds_min.x() + 0.5, sc.bounds_max.x() - 0.5),
                               rng.Uniform(sc.bounds_min.y() + 0.5, sc.bounds_max.y() - 0.5), rng.Uniform(0.5, 2.5));
      const Eigen::Vector3d other = me + Eigen::Vector3d(rng.Uniform(-3, 3), rng.Uniform(-3, 3), rng.Uniform(-0.25, 0.25));
      const std::vector<Eigen::Vector3d> agents = {other, me};
      const DynamicScene scene{&agents, 0.3, &moving};
      const Eigen::Vector3d sensor = me + Eigen::Vector3d(0, 0, 0.1);
      caster.CastRays(sensor, 1, scene, r.data());
      for (int i = 0; i < 500; ++i) {
        const double expected = caster.CastRayBruteForce(sensor, 2 * kPi * i / 500, 1, scene);
        INFO(name << " trial " << trial << " ray " << i);
        REQUIRE(r[i] == Approx(expected).margin(1e-4));
        ++checked;
      }
    }
  }
  CHECK(checked == 4 * 40 * 500);
}

TEST_CASE("LiDAR noise and dropout are seeded", "[env][lidar]") {
  SimConfig config;
  config.lidar.noise_sigma = 0.05;
  config.lidar.dropout = 0.1;
  const WorldModel model(LoadScenario("maze_02"), config);
  WorldState a = model.MakeState(), b = model.MakeState();
  model.Reset(9, 0, &a);
  model.Reset(9, 0, &b);
  CHECK(a.lidar_ranges == b.lidar_ranges);
  int max_range = 0;
  for (int i = 0; i < 500; ++i) max_range += a.lidar_ranges(0, i) == 12.0f;
  CHECK(max_range >= 25);  // ~10% dropout among 500 rays (plus genuine misses)
}
