// Every shipped config in configs/ that holds a "campaign" section is a valid campaign config, and the
// demo's hidden truth names every search axis and lies inside the search space.
#include "deflect/campaign/config.hpp"
#include "deflect/solver/config.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

namespace fs = std::filesystem;
using namespace deflect;

TEST_CASE("shipped campaign configs load with their phases and bindings", "[campaign][configs]") {
  int campaigns = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(DEFLECT_SOURCE_DIR) / "configs")) {
    if (entry.path().extension() != ".json") continue;
    const auto document = solver::read_json_file(entry.path().string());
    if (!document.contains("campaign")) continue;
    INFO(entry.path().filename().string());
    const auto config = campaign::load_campaign_config(entry.path().string());
    CHECK(config.axis_names.size() == 7);
    CHECK(config.bindings.size() == 7);
    CHECK(config.tolerance_m_s > 0.0);
    CHECK_FALSE(config.phases.empty());
    ++campaigns;
  }
  CHECK(campaigns >= 4);  // demo, inverse_test, inverse_test_coarse, dart_dimorphos
}

TEST_CASE("the demo's hidden truth covers every axis and lies inside the search space", "[campaign][configs]") {
  const std::string path = std::string(DEFLECT_SOURCE_DIR) + "/configs/demo.json";
  const auto document = solver::read_json_file(path);
  auto without_truth = document;
  without_truth.erase("truth");
  const auto config = campaign::campaign_config_from_json(without_truth, path);
  const auto& truth = document.at("truth").at("parameters");
  std::vector<double> point;
  for (const auto& axis : config.axis_names) {
    INFO(axis);
    REQUIRE(truth.contains(axis));
    point.push_back(truth.at(axis).get<double>());
  }
  const auto unit = config.phases.front().space.to_unit(point);
  for (int k = 0; k < unit.size(); ++k) {
    CHECK(unit[k] > 0.0);
    CHECK(unit[k] < 1.0);
  }
  // The campaign config must not carry the truth into run specs.
  CHECK_FALSE(config.run_template.contains("truth"));
}
