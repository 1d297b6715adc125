#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/core/version.hpp"

TEST_CASE("WriteFileAtomic replaces a file and ReadFile reads it back", "[core][io]") {
  const std::string path = std::string(COOPNAV_BINARY_DIR) + "/io_test_file.txt";
  coopnav::WriteFileAtomic(path, "first");
  coopnav::WriteFileAtomic(path, "second");
  REQUIRE(coopnav::ReadFile(path) == "second");
  REQUIRE_THROWS_WITH(coopnav::ReadFile(path, 3), Catch::Contains("larger than the limit"));
  const std::string dir = path + ".d";
  std::filesystem::create_directories(dir);
  REQUIRE_THROWS_WITH(coopnav::ReadFile(dir), Catch::Contains(dir + ": is a directory"));
  std::remove(path.c_str());
  REQUIRE_THROWS_WITH(coopnav::ReadFile(path), Catch::Contains("cannot open file"));
}

TEST_CASE("Version is MAJOR.MINOR.PATCH", "[core]") {
  const std::string v = coopnav::Version();
  REQUIRE(std::count(v.begin(), v.end(), '.') == 2);
}
