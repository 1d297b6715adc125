// Training configs with a "base": the chain is merge-patched (RFC 7386) file over base, and every
// bad chain (missing file, cycle, too deep, wrong type) is an error naming the file.
#include <catch2/catch.hpp>

#include <filesystem>

#include "coopnav/core/error.hpp"
#include "coopnav/core/io.hpp"
#include "coopnav/train/config.hpp"
#include "coopnav/train/mappo_trainer.hpp"
#include "core/json.hpp"
#include "support/tiny_trainer.hpp"

using namespace coopnav;
namespace fs = std::filesystem;

namespace {
std::string Dir(const std::string& name) { return coopnav::test::TempDir("config_base/" + name); }
void Write(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  WriteFileAtomic(path, text);
}
}  // namespace

TEST_CASE("A config's base is merge-patched under it, relative to the file's directory", "[train][config][base]") {
  const std::string d = Dir("chain");
  Write(d + "/common/root.json", R"({"episodes": 40, "rl": {"hidden": 32, "tau": 0.01}, "reward": {"vertical_proximity": true}})");
  Write(d + "/common/mid.json", R"({"base": "root.json", "rl": {"hidden": 48}, "curriculum": {"reinstate": "end"}})");
  Write(d + "/trial.json", R"({"base": "common/mid.json", "episodes": 7, "reward": {"vertical_proximity": null}})");
  const ConfigFile f = ReadTrainConfigFile(d + "/trial.json");
  CHECK_THAT(f.source, Catch::Contains("trial.json (base ") && Catch::Contains("mid.json, base ") && Catch::Contains("root.json)"));
  const detail::Json j = detail::Json::parse(f.text);
  CHECK_FALSE(j.contains("base"));
  const TrainConfig c = LoadTrainConfig(d + "/trial.json");
  CHECK(c.episodes == 7);                              // the file wins
  CHECK(c.rl.hidden == 48);                            // the nearer base wins over the farther
  CHECK(c.rl.tau == Approx(0.01));                     // objects merge key by key
  CHECK(c.curriculum.reinstate == CurriculumConfig::Reinstate::kEnd);
  CHECK_FALSE(c.task.reward.vertical_proximity);       // null deletes the key: back to the default
  // A file without a base reads as itself.
  CHECK(LoadTrainConfig(d + "/common/root.json").rl.hidden == 32);
  CHECK(ReadTrainConfigFile(d + "/common/root.json").source == d + "/common/root.json");
}

TEST_CASE("MAPPO configs take a base too", "[train][config][base]") {
  const std::string d = Dir("mappo");
  Write(d + "/base.json", R"({"algorithm": "mappo", "episodes": 9})");
  Write(d + "/trial.json", R"({"base": "base.json", "seed": 5})");
  const MappoTrainConfig c = LoadMappoTrainConfig(d + "/trial.json");
  CHECK(c.episodes == 9);
  CHECK(c.seed == 5);
}

TEST_CASE("Bad chains of bases are errors naming the file and the base", "[train][config][base][malformed]") {
  const std::string d = Dir("bad");
  Write(d + "/missing.json", R"({"base": "nowhere.json"})");
  REQUIRE_THROWS_WITH(LoadTrainConfig(d + "/missing.json"),
                      Catch::Contains("missing.json: /base") && Catch::Contains("nowhere.json") && Catch::Contains("no such file"));
  Write(d + "/a.json", R"({"base": "b.json"})");
  Write(d + "/b.json", R"({"base": "./a.json"})");
  REQUIRE_THROWS_WITH(LoadTrainConfig(d + "/a.json"),
                      Catch::Contains("b.json (base of " + d + "/a.json): /base") && Catch::Contains("cycle"));
  Write(d + "/self.json", R"({"base": "self.json"})");
  REQUIRE_THROWS_WITH(LoadTrainConfig(d + "/self.json"), Catch::Contains("cycle"));
  Write(d + "/number.json", R"({"base": 3})");
  REQUIRE_THROWS_WITH(LoadTrainConfig(d + "/number.json"), Catch::Contains("number.json: /base"));
  Write(d + "/empty.json", R"({"base": ""})");
  REQUIRE_THROWS_WITH(LoadTrainConfig(d + "/empty.json"), Catch::Contains("empty.json: /base"));
  Write(d + "/array_base.json", R"([1, 2])");
  Write(d + "/on_array.json", R"({"base": "array_base.json"})");
  REQUIRE_THROWS_WITH(LoadTrainConfig(d + "/on_array.json"), Catch::Contains("array_base.json"));
  // A chain one longer than the limit.
  for (int k = 0; k <= kMaxConfigBases; ++k) {
    Write(d + "/deep" + std::to_string(k) + ".json", R"({"base": "deep)" + std::to_string(k + 1) + R"(.json"})");
  }
  Write(d + "/deep" + std::to_string(kMaxConfigBases + 1) + ".json", "{}");
  REQUIRE_THROWS_WITH(LoadTrainConfig(d + "/deep0.json"), Catch::Contains("levels of base configs"));
  CHECK_NOTHROW(LoadTrainConfig(d + "/deep1.json"));  // exactly kMaxConfigBases bases
  // An error inside the merged document names the file and its base.
  Write(d + "/bad_field_base.json", R"({"rl": {"hidden": -1}})");
  Write(d + "/bad_field.json", R"({"base": "bad_field_base.json"})");
  REQUIRE_THROWS_WITH(LoadTrainConfig(d + "/bad_field.json"),
                      Catch::Contains("bad_field.json (base ") && Catch::Contains("/rl/hidden"));
}

TEST_CASE("An error in a base names the chain from the file passed, a base that is a directory says so", "[train][config][base][malformed]") {
  const std::string d = Dir("chain_errors");
  Write(d + "/common/root.json", R"({"rl": {"hidden": 32, "hidden": 48}})");
  Write(d + "/common/mid.json", R"({"base": "root.json"})");
  Write(d + "/trial.json", R"({"base": "common/mid.json"})");
  // Before: "<d>/common/root.json: duplicate key" only, not the file the user passed.
  REQUIRE_THROWS_WITH(LoadTrainConfig(d + "/trial.json"),
                      Catch::StartsWith(d + "/common/root.json (base of " + d + "/common/mid.json, base of " + d +
                                        "/trial.json): /rl/hidden: duplicate key \"hidden\""));
  Write(d + "/common/syntax.json", R"({"rl": )");
  Write(d + "/on_syntax.json", R"({"base": "common/syntax.json"})");
  REQUIRE_THROWS_WITH(LoadTrainConfig(d + "/on_syntax.json"),
                      Catch::StartsWith(d + "/common/syntax.json (base of " + d + "/on_syntax.json): invalid JSON"));
  // Before: "'common': no such file".
  Write(d + "/on_dir.json", R"({"base": "common"})");
  REQUIRE_THROWS_WITH(LoadTrainConfig(d + "/on_dir.json"),
                      Catch::StartsWith(d + "/on_dir.json: /base: 'common' is a directory, not a config file"));
}
