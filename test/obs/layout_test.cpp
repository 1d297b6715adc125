#include <catch2/catch.hpp>

#include <string>

#include "coopnav/core/error.hpp"
#include "coopnav/obs/observation.hpp"

using namespace coopnav;

TEST_CASE("The paper layout is kObsBlocks: 33 entries, named as ObsFieldName names them", "[obs][layout]") {
  const ObsLayout& paper = ObsLayout::Paper();
  CHECK(paper.dim() == 33);
  CHECK(paper.is_paper());
  REQUIRE(paper.blocks().size() == kObsBlocks.size());
  CHECK(paper.Describe() == "goal:3,velocity:3,lidar:8,lidar_delta:8,prev_action:3,memory:4,omega:4");
  for (int i = -1; i <= kObsDim; ++i) CHECK(std::string(paper.FieldName(i)) == ObsFieldName(i));
  REQUIRE(paper.Find("omega") != nullptr);
  CHECK(paper.Find("omega")->begin == kObsOmegaBegin);
  CHECK(paper.Find("guide") == nullptr);
  CHECK(ObservationLayout(ObsConfig{}) == paper);
}

TEST_CASE("ObsLayout::Append puts a block after the paper's and refuses a bad one", "[obs][layout]") {
  ObsLayout layout;
  layout.Append("extra", 5, -1.0f, 1.0f);
  CHECK(layout.dim() == 38);
  CHECK_FALSE(layout.is_paper());
  CHECK(layout.Find("extra")->begin == 33);
  CHECK(std::string(layout.FieldName(32)) == "omega");
  CHECK(std::string(layout.FieldName(33)) == "extra");
  CHECK(std::string(layout.FieldName(37)) == "extra");
  CHECK(std::string(layout.FieldName(38)) == "?");
  CHECK(layout != ObsLayout::Paper());
  CHECK_THROWS_WITH(layout.Append("extra", 1, 0.0f, 1.0f), Catch::Contains("\"extra\" is already in the layout"));
  CHECK_THROWS_WITH(layout.Append("empty", 0, 0.0f, 1.0f), Catch::Contains("size >= 1, got 0"));
  CHECK_THROWS_WITH(layout.Append("flat", 1, 1.0f, 1.0f), Catch::Contains("low < high"));
  CHECK_THROWS_WITH(layout.Append("", 1, 0.0f, 1.0f), Catch::Contains("needs a name"));
  CHECK(layout.dim() == 38);  // a refused block leaves the layout as it was
}

TEST_CASE("An ObservationWindow is as wide as its layout and refuses another width", "[obs][layout]") {
  ObservationWindow window(2, 5);
  CHECK(window.width() == 5);
  Eigen::VectorXf a = Eigen::VectorXf::Constant(5, 1.0f), b = Eigen::VectorXf::Constant(5, 2.0f);
  window.Reset(a);
  window.Push(b);
  ObsMatrix m;
  window.Ordered(&m);
  REQUIRE(m.rows() == 2);
  REQUIRE(m.cols() == 5);
  CHECK(m(0, 4) == 1.0f);
  CHECK(m(1, 4) == 2.0f);
  CHECK(window.newest()[4] == 2.0f);
  CHECK_THROWS_WITH(window.Push(Eigen::VectorXf::Zero(33)), Catch::Contains("expected an observation of 5 entries, got 33"));
  CHECK_THROWS_WITH(ObservationWindow(2, 0), Catch::Contains("width must be >= 1"));
}
