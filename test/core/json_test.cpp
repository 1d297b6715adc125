#include <catch2/catch.hpp>

#include "coopnav/core/error.hpp"
#include "core/json.hpp"

using coopnav::Error;
using coopnav::detail::FieldReader;
using coopnav::detail::JsonView;
using coopnav::detail::ParseJsonStrict;

TEST_CASE("ParseJsonStrict rejects duplicate keys, naming the key", "[core][json]") {
  REQUIRE_THROWS_WITH(ParseJsonStrict(R"({"a":1,"b":{"c":1,"c":2}})", "x.json"),
                      Catch::Contains("x.json") && Catch::Contains("duplicate key \"c\""));
  REQUIRE_NOTHROW(ParseJsonStrict(R"({"a":{"c":1},"b":{"c":2}})", "x.json"));
}

TEST_CASE("A duplicate key deep in a file is reported with its JSON pointer", "[core][json]") {
  REQUIRE_THROWS_WITH(ParseJsonStrict(R"({"a":1,"a":2})", "x.json"), Catch::Equals("x.json: /a: duplicate key \"a\""));
  // Array indices count primitive elements, objects and arrays alike; keys are escaped (RFC 6901).
  const std::string deep = R"({"obstacles":[{"box":{}},7,[1,[2]],{"wall":{"from":[1,2],"to":[3,4],"from":[5,6]}}]})";
  REQUIRE_THROWS_WITH(ParseJsonStrict(deep, "m.json"), Catch::Equals("m.json: /obstacles/3/wall/from: duplicate key \"from\""));
  REQUIRE_THROWS_WITH(ParseJsonStrict(R"({"p":[{"a/b~":0,"a/b~":1}]})", "e.json"),
                      Catch::Equals("e.json: /p/0/a~1b~0: duplicate key \"a/b~\""));
  REQUIRE_NOTHROW(ParseJsonStrict(R"({"a":[{"k":1},{"k":2}],"b":{"k":{"k":3}}})", "ok.json"));
}

TEST_CASE("A UTF-8 byte-order mark is ignored at the start of a file and invalid elsewhere", "[core][json]") {
  // Documented in docs/scenario-format.md (editors on Windows write one).
  const std::string bom = "\xEF\xBB\xBF";
  CHECK(ParseJsonStrict(bom + R"({"a": 1})", "bom.json")["a"] == 1);
  REQUIRE_THROWS_WITH(ParseJsonStrict(R"({"a": )" + bom + "1}", "bom.json"), Catch::StartsWith("bom.json: invalid JSON"));
  REQUIRE_THROWS_WITH(ParseJsonStrict(bom + bom + "{}", "bom.json"), Catch::StartsWith("bom.json: invalid JSON"));
}

TEST_CASE("ParseJsonStrict rejects deep nesting and bad syntax", "[core][json]") {
  std::string deep(100000, '[');
  REQUIRE_THROWS_AS(ParseJsonStrict(deep, "deep.json"), Error);
  REQUIRE_THROWS_WITH(ParseJsonStrict("{\"a\": NaN}", "n.json"), Catch::Contains("n.json: invalid JSON"));
  REQUIRE_THROWS_AS(ParseJsonStrict("{\"a\": 1", "t.json"), Error);
  REQUIRE_THROWS_AS(ParseJsonStrict("\"\xff\xfe\"", "u.json"), Error);
}

TEST_CASE("JsonView names the JSON pointer of a bad value", "[core][json]") {
  REQUIRE_THROWS_WITH(ParseJsonStrict(R"({"v": 1e500})", "m.json"), Catch::Contains("number overflow"));
  const auto j = ParseJsonStrict(R"({"obstacles":[{"size":[1,2]}], "v": "x"})", "m.json");
  JsonView root(j, "m.json");
  REQUIRE_THROWS_WITH(root["obstacles"][0]["size"].Vector3(),
                      Catch::StartsWith("m.json: /obstacles/0/size: expected 3 numbers"));
  REQUIRE_THROWS_WITH(root["missing"].Number(), Catch::Contains("missing required key \"missing\""));
  REQUIRE_THROWS_WITH(root["v"].Number(), Catch::Contains("/v: expected a number"));
}

TEST_CASE("FieldReader keeps defaults, checks ranges, rejects unknown keys", "[core][json]") {
  const auto j = ParseJsonStrict(R"({"dt": 0.2, "n": 3, "typo": true})", "c.json");
  double dt = 0.1, other = 5.0;
  int n = 1;
  FieldReader r(JsonView(j, "c.json"));
  r.Number("dt", &dt, 0.0, 1.0);
  r.Number("other", &other);
  r.Integer("n", &n, 1, 10);
  CHECK(dt == 0.2);
  CHECK(other == 5.0);
  CHECK(n == 3);
  REQUIRE_THROWS_WITH(r.Finish(), Catch::StartsWith("c.json: /typo: unknown key"));

  const auto bad = ParseJsonStrict(R"({"n": 30})", "c.json");
  FieldReader r2(JsonView(bad, "c.json"));
  REQUIRE_THROWS_WITH(r2.Integer("n", &n, 1, 10), Catch::Contains("/n: expected an integer in [1, 10], got 30"));
}
