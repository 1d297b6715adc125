#include "coopnav/rl/config.hpp"

#include <catch2/catch.hpp>

#include "coopnav/core/error.hpp"

TEST_CASE("MasacConfig defaults follow the paper's hyper-parameter table", "[rl][config]") {
  const coopnav::MasacConfig c;
  CHECK(c.window == 16);
  CHECK(c.hidden == 128);
  CHECK(c.num_experts == 4);
  CHECK(c.batch_size == 128);
  CHECK(c.gamma == Approx(0.99f));
  CHECK(c.tau == Approx(0.001f));
  CHECK(c.actor_lr == Approx(5e-5f));
  CHECK(c.alpha_lr == Approx(2e-5f));
  CHECK(c.replay_capacity == 120000);
  CHECK(c.coop_capacity == 60000);
  CHECK(c.ind_capacity == 5000);
  CHECK(c.beta_min == Approx(0.03f));
  CHECK(c.beta_max == Approx(0.40f));
  CHECK(c.bc_lambda == Approx(1.0f / 3.0f));
  CHECK(c.tau_gap == 100);
  CHECK(c.target_entropy == Approx(-3.0f));
  CHECK_NOTHROW(c.Validate());
}

TEST_CASE("ParseMasacConfig reads fields, keeps defaults and round-trips", "[rl][config]") {
  const auto c = coopnav::ParseMasacConfig(R"({"moe": false, "batch_size": 32, "gamma": 0.9})", "x.json");
  CHECK_FALSE(c.moe);
  CHECK(c.batch_size == 32);
  CHECK(c.gamma == Approx(0.9f));
  CHECK(c.window == 16);
  const auto back = coopnav::ParseMasacConfig(coopnav::MasacConfigToJson(c), "back.json");
  CHECK(coopnav::MasacConfigToJson(back) == coopnav::MasacConfigToJson(c));
}

TEST_CASE("ParseMasacConfig names the file and field of bad input", "[rl][config]") {
  auto message = [](const std::string& text) {
    try {
      coopnav::ParseMasacConfig(text, "rl.json");
    } catch (const coopnav::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK_THAT(message(R"({"gama": 0.9})"), Catch::Contains("rl.json") && Catch::Contains("gama"));
  CHECK_THAT(message(R"({"gamma": 1.5})"), Catch::Contains("gamma"));
  CHECK_THAT(message(R"({"batch_size": 0})"), Catch::Contains("batch_size"));
  CHECK_THAT(message(R"({"moe": 1})"), Catch::Contains("moe"));
  CHECK_THAT(message(R"({"beta_min": 0.5, "beta_max": 0.1})"), Catch::Contains("beta_max"));
  CHECK_THAT(message(R"({"pair_quota": 20000})"), Catch::Contains("pair_quota"));
}

TEST_CASE("data/configs/masac.json holds exactly the defaults", "[rl][config]") {
  const auto c = coopnav::LoadMasacConfig(std::string(COOPNAV_SOURCE_DIR) + "/data/configs/masac.json");
  CHECK(coopnav::MasacConfigToJson(c) == coopnav::MasacConfigToJson(coopnav::MasacConfig{}));
}
