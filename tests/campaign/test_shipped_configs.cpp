// Every shipped config in configs/ that holds a "campaign" section is a valid campaign config, and the
// demo's hidden truth names every search axis and lies inside the search space.
#include "deflect/campaign/config.hpp"
#include "deflect/solver/config.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace deflect;

TEST_CASE("shipped campaign configs load with their phases and bindings", "[campaign][configs]") {
  int campaigns = 0;
  std::vector<fs::path> files;
  for (const char* folder : {"configs", "configs/ladder"})  // configs/paper holds the paper's record, not configs
    for (const auto& entry : fs::directory_iterator(fs::path(DEFLECT_SOURCE_DIR) / folder)) files.push_back(entry.path());
  for (const auto& path : files) {
    if (path.extension() != ".json") continue;
    const auto document = solver::read_json_file(path.string());
    if (!document.contains("campaign")) continue;
    INFO(path.filename().string());
    const auto config = campaign::load_campaign_config(path.string());
    CHECK(config.axis_names.size() == 7);
    CHECK(config.bindings.size() == 7);
    CHECK(config.tolerance_m_s > 0.0);
    CHECK_FALSE(config.phases.empty());
    ++campaigns;
  }
  // demo, inverse_test, inverse_test_coarse, dart_dimorphos, 4 ladder rungs
  CHECK(campaigns >= 8);
}

namespace {

// The keys in which a resolution rung may differ from configs/inverse_test_coarse.json: everything
// else (shape, impact, material, campaign search) is the same inverse test, so a ladder measures
// resolution alone.
bool rung_may_change(const std::string& pointer) {
  for (const char* prefix : {"/description", "/problem/resolution", "/problem/crater", "/impactor/particles_per_radius",
                             "/impactor/allow_under_resolved", "/numerics/time_bins", "/campaign/name",
                             "/campaign/_note"}) {
    if (pointer.rfind(prefix, 0) == 0) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("the resolution ladder's rungs are the coarse inverse test at other resolutions",
          "[campaign][configs]") {
  const fs::path configs = fs::path(DEFLECT_SOURCE_DIR) / "configs";
  const auto coarse = solver::read_json_file((configs / "inverse_test_coarse.json").string());
  std::vector<fs::path> rungs;
  for (const auto& entry : fs::directory_iterator(configs / "ladder"))
    if (entry.path().extension() == ".json") rungs.push_back(entry.path());
  CHECK(rungs.size() >= 4);
  std::vector<double> spacings;
  for (const auto& path : rungs) {
    INFO(path.filename().string());
    const auto rung = solver::read_json_file(path.string());
    for (const auto& operation : nlohmann::json::diff(coarse, rung)) {
      const auto pointer = operation.at("path").get<std::string>();
      INFO(pointer);
      CHECK(rung_may_change(pointer));
    }
    // A resolved impactor on every rung (the coarse config's one particle is the gap this closes).
    CHECK(rung.at("impactor").at("particles_per_radius").get<double>() >= 3.0);
    CHECK(rung.at("numerics").at("time_bins").at("max_bins").get<int>() > 0);
    spacings.push_back(rung.at("problem").at("resolution").at("spacing_at_impact_m").get<double>());
  }
  std::sort(spacings.begin(), spacings.end());
  REQUIRE(spacings.size() >= 4);
  for (std::size_t k = 1; k < spacings.size(); ++k) CHECK(spacings[k] / spacings[k - 1] == Approx(2.0));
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
