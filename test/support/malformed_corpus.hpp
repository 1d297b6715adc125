// Shared check for the checked-in malformed-input corpora (test/data/bad_*/): every file listed
// in the directory's expected_errors.json (file -> substring) is rejected by `load` with a
// coopnav::Error (never an InternalError) whose one-line message names the file and contains
// the expected substring; every file of the directory has an expectation.
#pragma once

#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "core/json.hpp"

namespace coopnav::test {

template <typename Load>
void CheckMalformedCorpus(const std::string& dir, std::size_t min_files, Load load) {
  const auto manifest = detail::ParseJsonStrict(ReadFile(dir + "expected_errors.json"), "expected_errors.json");
  REQUIRE(manifest.size() >= min_files);
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().filename() != "expected_errors.json") ++files;
  }
  CHECK(files == manifest.size());
  for (const auto& item : manifest.items()) {
    INFO(item.key());
    try {
      load(dir + item.key());
      FAIL("accepted " << item.key());
    } catch (const InternalError& e) {
      FAIL("internal error for " << item.key() << ": " << e.what());
    } catch (const Error& e) {
      const std::string message = e.what();
      CHECK_THAT(message, Catch::Contains(item.value().get<std::string>()));
      CHECK_THAT(message, Catch::Contains(item.key()));  // names the file
      CHECK(message.find('\n') == std::string::npos);   // one line
    }
  }
}

}  // namespace coopnav::test
