#include <catch2/catch.hpp>

#include <iterator>
#include <string>

#include "coopnav/core/error.hpp"
#include "coopnav/obs/observation.hpp"

using namespace coopnav;

TEST_CASE("BuildObservation lays out the 33 numbers of S6", "[obs][observation]") {
  AgentObsInput in;
  in.position = {2.0, 3.0, 1.8};
  in.goal = {12.0, 3.0, 1.8};          // 10 m ahead, d_max = 20 -> (0.5, 0, 0)
  in.velocity = {1.0, -0.5, 0.2};      // / (2, 2, 1) -> (0.5, -0.25, 0.2)
  in.sectors << 1, 1, 0.2f, 1, 1, 1, 0.1f, 1;
  in.prev_sectors << 1, 1, 0.3f, 1, 1, 1, 0.1f, 0.5f;
  in.prev_action = {0.5, -1.0, 0.0};
  in.memory << 1.0f, 0.5f, 0.25f, 1.0f;
  const ObsScales scales{20.0, 2.0, 1.0};
  const Observation o = BuildObservation(in, scales, 0.25);

  // Blocked sectors 2 and 6: n = 2, g = 3 -> omega = (0, 0, 1 * 2/5, 6/8).
  const float expected[kObsDim] = {
      0.5f, 0.0f, 0.0f,                                    // goal
      0.5f, -0.25f, 0.2f,                                  // velocity
      1, 1, 0.2f, 1, 1, 1, 0.1f, 1,                        // sectors
      0, 0, 0.1f, 0, 0, 0, 0, -0.5f,                       // delta = previous - current
      0.5f, -1.0f, 0.0f,                                   // previous action
      1.0f, 0.5f, 0.25f, 1.0f,                             // memory
      0.0f, 0.0f, 0.4f, 0.75f};                            // omega
  for (int i = 0; i < kObsDim; ++i) {
    INFO("index " << i);
    CHECK(o[i] == Approx(expected[i]).margin(1e-6));
  }
}

TEST_CASE("The goal vector's z is divided by d_max (S6) unless a height scale is given", "[obs][observation]") {
  AgentObsInput in;
  in.position = {2.0, 3.0, 2.5};
  in.goal = {12.0, 3.0, 1.5};  // 10 m ahead, 1 m below
  ObsScales scales{20.0, 2.0, 1.0};
  CHECK(BuildObservation(in, scales, 0.25)[2] == Approx(-0.05f));  // -1 / 20
  scales.d_z = 2.4;                                                 // the flight volume's height
  const Observation o = BuildObservation(in, scales, 0.25);
  CHECK(o[0] == Approx(0.5f));  // x and y keep d_max
  CHECK(o[2] == Approx(-1.0f / 2.4f));
}

TEST_CASE("lidar_log encodes indices 6-21 as log(1 + c d/R) / log(1 + c), omega keeps d/R", "[obs][observation]") {
  // Hand-computed with c = R / r0 = 12 / 0.5 = 24: log1p(24 * 0.025) / log1p(24) = 0.470004 /
  // 3.218876 = 0.146015 (0.3 m, body contact); 0.25 (3 m) -> 1.945910 / 3.218876 = 0.604531.
  SectorReadings r;
  r << 0.0f, 0.025f, 0.25f, 1.0f, 1.0f, 1.0f, 0.5f, 1.0f;
  const SectorReadings e = EncodeLidar(r, 24.0);
  CHECK(e[0] == Approx(0.0f).margin(1e-7));
  CHECK(e[1] == Approx(0.146015f).epsilon(1e-5));
  CHECK(e[2] == Approx(0.604531f).epsilon(1e-5));
  CHECK(e[3] == Approx(1.0f).epsilon(1e-6));
  CHECK(e[6] == Approx(0.796846f).epsilon(1e-5));
  CHECK(EncodeLidar(r, 0.0) == r);  // off: the S4 reading itself

  AgentObsInput in;
  in.sectors = r;
  in.prev_sectors = SectorReadings::Ones();
  ObsScales scales{20.0, 2.0, 1.0};
  const Observation linear = BuildObservation(in, scales, 0.25);
  scales.lidar_log = 24.0;
  const Observation log = BuildObservation(in, scales, 0.25);
  for (int k = 0; k < kNumSectors; ++k) {
    INFO("sector " << k);
    CHECK(log[kObsLidarBegin + k] == Approx(e[k]).margin(1e-6));
    CHECK(log[kObsLidarDeltaBegin + k] == Approx(1.0f - e[k]).margin(1e-6));  // previous (1) - current
  }
  for (int i = kObsOmegaBegin; i < kObsDim; ++i) CHECK(log[i] == linear[i]);  // omega from d/R
  for (int i = 0; i < kObsLidarBegin; ++i) CHECK(log[i] == linear[i]);
}

TEST_CASE("Index constants name the S6 ranges", "[obs][observation]") {
  CHECK(kObsGoalBegin == 0);
  CHECK(kObsVelocityBegin == 3);
  CHECK(kObsLidarBegin == 6);
  CHECK(kObsLidarDeltaBegin == 14);
  CHECK(kObsPrevActionBegin == 22);
  CHECK(kObsMemoryBegin == 25);
  CHECK(kObsOmegaBegin == 29);
  CHECK(kObsDim == 33);
}

TEST_CASE("kObsBlocks lists the S6 blocks with ObsFieldName's names and the documented ranges", "[obs][observation]") {
  // The table at the top of obs/layout.hpp (docs/task.md), written out.
  struct Expected {
    const char* name;
    int begin, size;
    float low, high;
  };
  const Expected expected[] = {{"goal", 0, 3, -1, 1},        {"velocity", 3, 3, -1, 1}, {"lidar", 6, 8, 0, 1},
                               {"lidar_delta", 14, 8, -1, 1}, {"prev_action", 22, 3, -1, 1}, {"memory", 25, 4, 0, 1},
                               {"omega", 29, 4, 0, 1}};
  REQUIRE(kObsBlocks.size() == std::size(expected));
  for (std::size_t b = 0; b < kObsBlocks.size(); ++b) {
    INFO("block " << b);
    CHECK(std::string(kObsBlocks[b].name) == expected[b].name);
    CHECK(kObsBlocks[b].begin == expected[b].begin);
    CHECK(kObsBlocks[b].size == expected[b].size);
    CHECK(kObsBlocks[b].low == expected[b].low);
    CHECK(kObsBlocks[b].high == expected[b].high);
    for (int i = kObsBlocks[b].begin; i < kObsBlocks[b].begin + kObsBlocks[b].size; ++i)
      CHECK(std::string(ObsFieldName(i)) == kObsBlocks[b].name);
  }
}

TEST_CASE("ObservationWindow pads with the first observation at reset", "[obs][observation]") {
  ObservationWindow window(3);
  Observation a = Observation::Constant(1.0f), b = Observation::Constant(2.0f), c = Observation::Constant(3.0f),
              d = Observation::Constant(4.0f);
  window.Reset(a);
  ObsMatrix m;
  window.Ordered(&m);
  REQUIRE(m.rows() == 3);
  CHECK(m(0, 0) == 1.0f);
  CHECK(m(2, 32) == 1.0f);
  window.Push(b);
  window.Ordered(&m);
  CHECK(m(0, 5) == 1.0f);
  CHECK(m(1, 5) == 1.0f);
  CHECK(m(2, 5) == 2.0f);
  window.Push(c);
  window.Push(d);
  window.Ordered(&m);
  CHECK(m(0, 0) == 2.0f);
  CHECK(m(1, 0) == 3.0f);
  CHECK(m(2, 0) == 4.0f);
  CHECK(window.newest()[0] == 4.0f);
}

TEST_CASE("MappoView picks indices 0-13 and 22-28", "[obs][observation]") {
  Observation o;
  for (int i = 0; i < kObsDim; ++i) o[i] = static_cast<float>(i);
  const MappoObservation m = MappoView(o);
  const int expected[kMappoObsDim] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 22, 23, 24, 25, 26, 27, 28};
  for (int i = 0; i < kMappoObsDim; ++i) CHECK(m[i] == static_cast<float>(expected[i]));
}

TEST_CASE("GlobalState concatenates the agents' observations, CriticInput appends the joint action",
          "[obs][observation]") {
  ObsMatrix obs(2, kObsDim);
  for (int i = 0; i < kObsDim; ++i) {
    obs(0, i) = static_cast<float>(i);
    obs(1, i) = static_cast<float>(100 + i);
  }
  const Eigen::VectorXf s = GlobalState(obs);
  REQUIRE(s.size() == 66);
  CHECK(s[32] == 32.0f);
  CHECK(s[33] == 100.0f);
  CHECK(s[65] == 132.0f);
  Eigen::MatrixX3d a(2, 3);
  a << 0.1, 0.2, 0.3, -0.1, -0.2, -0.3;
  const Eigen::VectorXf x = CriticInput(obs, a);
  REQUIRE(x.size() == 72);
  CHECK(x[66] == Approx(0.1f));
  CHECK(x[69] == Approx(-0.1f));
  CHECK(x[71] == Approx(-0.3f));
  CHECK_THROWS_AS(CriticInput(obs, Eigen::MatrixX3d::Zero(3, 3)), Error);
}
