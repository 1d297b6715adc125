#include "coopnav/rl/config.hpp"

#include <cmath>

#include <catch2/catch.hpp>

#include "coopnav/core/error.hpp"
#include "coopnav/rl/mappo.hpp"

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

TEST_CASE("Validate checks a config built in code against the same field list as a file", "[rl][config]") {
  using Catch::Matchers::Contains;
  coopnav::MasacConfig m;
  m.window = 2000;  // above the list's bound, which a file could not hold either
  CHECK_THROWS_WITH(m.Validate(), Contains("MasacConfig: /window: expected an integer in [1, 1024], got 2000"));
  CHECK_THROWS_WITH(coopnav::ParseMasacConfig(R"({"window": 2000})", "m.json"),
                    Contains("m.json: /window: expected an integer in [1, 1024], got 2000"));
  m = coopnav::MasacConfig{};
  m.gamma = std::nanf("");
  CHECK_THROWS_WITH(m.Validate("cfg"), Contains("cfg: /gamma: expected a finite number"));
  m = coopnav::MasacConfig{};
  m.initial_alpha = 1e-8f;  // the list's lower bound, as a float (below 1e-8 as a double)
  CHECK_NOTHROW(m.Validate());
  m.pair_quota = m.scenario_quota + 1;  // a rule between fields
  CHECK_THROWS_WITH(m.Validate(), Contains("/pair_quota: expected <= scenario_quota"));

  coopnav::MappoConfig p;
  p.epochs = 0;
  CHECK_THROWS_WITH(p.Validate(), Contains("MappoConfig: /epochs: expected an integer in [1, 10000], got 0"));
  p = coopnav::MappoConfig{};
  p.clip_ratio = 1.0f;  // within the list's closed [0, 1], outside the open interval the rule states
  CHECK_THROWS_WITH(p.Validate(), Contains("/clip_ratio: expected in (0, 1)"));
}
