#include <catch2/catch.hpp>

#include <cmath>
#include <set>

#include "coopnav/core/rng.hpp"

using coopnav::Rng;

TEST_CASE("Rng with the same seed gives the same sequence", "[core][rng]") {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const auto x = a.NextU64();
    REQUIRE(x == b.NextU64());
    differs = differs || x != c.NextU64();
  }
  REQUIRE(differs);
}

TEST_CASE("Rng uniform and normal have the right moments", "[core][rng]") {
  Rng rng(7);
  const int n = 200000;
  double su = 0, sn = 0, sn2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.Uniform();
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
    su += u;
    const double z = rng.Normal();
    sn += z;
    sn2 += z * z;
  }
  CHECK(su / n == Approx(0.5).margin(0.005));
  CHECK(sn / n == Approx(0.0).margin(0.01));
  CHECK(sn2 / n == Approx(1.0).margin(0.01));
}

TEST_CASE("Rng UniformInt covers its range without bias", "[core][rng]") {
  Rng rng(3);
  int counts[5] = {0, 0, 0, 0, 0};
  for (int i = 0; i < 50000; ++i) counts[rng.UniformInt(5)]++;
  for (int c : counts) CHECK(c == Approx(10000).margin(400));
}

TEST_CASE("Rng forks give distinct, reproducible streams", "[core][rng]") {
  Rng a(1), b(1);
  Rng a0 = a.Fork(0), a1 = a.Fork(1);
  Rng b0 = b.Fork(0);
  REQUIRE(a0.NextU64() == b0.NextU64());
  std::set<std::uint64_t> firsts;
  Rng root(5);
  for (int s = 0; s < 64; ++s) firsts.insert(root.Fork(s).NextU64());
  REQUIRE(firsts.size() == 64);
  (void)a1;
}

TEST_CASE("Rng state round-trips", "[core][rng]") {
  Rng a(11);
  a.NextU64();
  Rng b(0);
  b.set_state(a.state());
  REQUIRE(a.NextU64() == b.NextU64());
}
