#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "intervention/test_util.hpp"

using namespace coopnav;
using namespace coopnav::test;

TEST_CASE("OverrideAction flies at 0.8 of full speed and holds altitude", "[intervention]") {
  const OverrideActionConfig c;
  const Eigen::Vector3d a = OverrideAction(0.0, 1.5, 1.8, c);
  CHECK(a.x() == Approx(0.8));
  CHECK(a.y() == Approx(0.0).margin(1e-12));
  CHECK(a.z() == Approx(0.3));
  const Eigen::Vector3d b = OverrideAction(kPi / 2, 4.0, 1.8, c);
  CHECK(b.x() == Approx(0.0).margin(1e-12));
  CHECK(b.y() == Approx(0.8));
  CHECK(b.z() == Approx(-1.0));
}
