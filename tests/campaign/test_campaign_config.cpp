// The campaign config: a good one is read completely; bad ones are refused with the file, the JSON
// pointer and what is allowed.
#include "campaign_test_support.hpp"

#include "deflect/campaign/config.hpp"
#include "deflect/solver/config.hpp"

#include <catch2/catch.hpp>

using deflect::campaign::campaign_config_from_json;
using deflect::solver::ConfigError;
using nlohmann::json;

namespace {

json good_document() { return deflect::test::model_campaign_document("/bin/true"); }

// The error message of parsing `doc`, or "" when it is accepted.
std::string error_of(const json& doc) {
  try {
    (void)campaign_config_from_json(doc, "bad.json");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("a campaign config is read with its phases, bindings and run template", "[config]") {
  const auto config = campaign_config_from_json(good_document(), "campaign.json");
  CHECK(config.name == "model-test");
  CHECK(config.seed == 20221001u);
  CHECK(config.phases.size() == 2);
  CHECK(config.axis_names == std::vector<std::string>{"Y_d0_Pa", "Y_s0_Pa", "neg_P_min_Pa", "porosity"});
  CHECK(config.phases[0].first_scan_runs == 10);
  CHECK(config.phases[1].batch_max == 4);
  CHECK(config.window_low() == Approx(-0.021));
  CHECK(config.window_high() == Approx(-0.019));
  CHECK_FALSE(config.run_template.contains("campaign"));
  CHECK(config.launcher.kind == "local");
  CHECK(config.launcher.cores == 2);

  // The bound parameters land at their pointers; the negate transform turns a magnitude into a limit.
  const auto spec = deflect::campaign::make_run_spec(config, {50.0, 2e4, 3e5, 0.25});
  CHECK(spec.at(json::json_pointer("/target/material/strength/Y_d0_Pa")).get<double>() == 50.0);
  CHECK(spec.at(json::json_pointer("/target/material/strength/Y_s0_Pa")).get<double>() == 2e4);
  CHECK(spec.at(json::json_pointer("/target/material/damage/P_min_Pa")).get<double>() == -3e5);
  CHECK(spec.at(json::json_pointer("/target/material/porosity/porosity")).get<double>() == 0.25);
  CHECK(spec.at("controls") == good_document().at("controls"));
}

TEST_CASE("the paper's search spaces are accepted as phases", "[config]") {
  const auto spaces = deflect::test::read_json(std::string(DEFLECT_SOURCE_DIR) + "/configs/paper/search_spaces.json");
  json doc = good_document();
  doc["campaign"]["phases"] = json::array();
  for (const auto& phase : spaces.at("phases")) {
    doc["campaign"]["phases"].push_back({{"name", phase.at("name")},
                                         {"axes", phase.at("axes")},
                                         {"constraints", {"Y_d0_Pa < Y_s0_Pa", "G_d0_Pa < G_s0_Pa",
                                                          "abs(neg_Pd_min_Pa) < abs(neg_P_min_Pa)"}},
                                         {"scans", 3},
                                         {"first_scan_runs", doc["campaign"]["phases"].empty() ? 40 : 0}});
  }
  doc["campaign"]["bindings"] = json::array();
  doc["target"]["material"] = json::object();
  for (const char* axis : {"Y_s0_Pa", "Y_d0_Pa", "G_s0_Pa", "G_d0_Pa", "neg_P_min_Pa", "neg_Pd_min_Pa", "porosity"}) {
    doc["target"]["material"][axis] = 1.0;
    doc["campaign"]["bindings"].push_back({{"axis", axis}, {"pointer", std::string("/target/material/") + axis}});
  }
  const auto config = campaign_config_from_json(doc, "paper.json");
  REQUIRE(config.phases.size() == 3);
  CHECK(config.phases[0].name == "strong intact rock");
  CHECK(config.phases[2].space.axes()[config.phases[2].space.axis_index("porosity")].max == 0.26);
}

TEST_CASE("bad campaign configs are refused naming the file, the pointer and what is allowed", "[config]") {
  struct Case {
    const char* what;
    std::function<void(json&)> edit;
    std::vector<std::string> expected;  // fragments of the message
  };
  const std::vector<Case> cases = {
      {"unknown key", [](json& d) { d["campaign"]["sed"] = 1; }, {"bad.json", "/campaign/sed", "unknown key"}},
      {"unknown key in a phase", [](json& d) { d["campaign"]["phases"][0]["scan"] = 2; },
       {"/campaign/phases/0/scan", "unknown key"}},
      {"zero-width target window", [](json& d) { d["campaign"]["target"]["tolerance_m_s"] = 0.0; },
       {"/campaign/target/tolerance_m_s", "(0,"}},
      {"phases with different axes",
       [](json& d) { d["campaign"]["phases"][1]["axes"].erase("porosity"); },
       {"/campaign/phases/1/axes", "expected the axes of phase 0"}},
      {"first phase without a first scan", [](json& d) { d["campaign"]["phases"][0].erase("first_scan_runs"); },
       {"/campaign/phases/0/first_scan_runs", "[2, 100000]"}},
      {"batch min above max", [](json& d) { d["campaign"]["phases"][0]["batch"] = {{"min", 9}, {"max", 4}}; },
       {"/campaign/phases/0/batch/max", ">= batch/min"}},
      {"constraints that leave no volume",
       [](json& d) {
         d["campaign"]["phases"][0]["axes"]["Y_d0_Pa"] = {{"min", 1e7}, {"max", 1e8}, {"scale", "log"}};
       },
       {"/campaign/phases/0", "Y_d0_Pa < Y_s0_Pa"}},
      {"a sliver of volume",  // Y_d0 > Y_s0 holds only in a corner of about 1e-8 of the box
       [](json& d) {
         d["campaign"]["phases"][0]["axes"]["Y_d0_Pa"] = {{"min", 1e1}, {"max", 1.001e3}, {"scale", "log"}};
         d["campaign"]["phases"][0]["constraints"] = {"Y_d0_Pa > Y_s0_Pa"};
       },
       {"/campaign/phases/0/constraints", "no volume"}},
      {"a binding to an unknown axis", [](json& d) { d["campaign"]["bindings"][0]["axis"] = "Y_s_Pa"; },
       {"/campaign/bindings/0/axis", "expected one of the axes"}},
      {"an axis without binding", [](json& d) { d["campaign"]["bindings"].erase(3); },
       {"/campaign/bindings", "'porosity' has none"}},
      {"a pointer outside the template", [](json& d) { d["campaign"]["bindings"][0]["pointer"] = "/nowhere/Y_s0_Pa"; },
       {"/campaign/bindings/0/pointer", "parent /nowhere"}},
      {"an unknown transform", [](json& d) { d["campaign"]["bindings"][2]["transform"] = "abs"; },
       {"/campaign/bindings/2/transform", "identity, negate"}},
      {"an unknown launcher", [](json& d) { d["campaign"]["launcher"]["kind"] = "pbs"; },
       {"/campaign/launcher/kind", "inprocess, local, slurm"}},
      {"no t_end in the template", [](json& d) { d["controls"].erase("t_end_s"); },
       {"/campaign/t_end_pointer", "simulated end time"}},
      {"no campaign section", [](json& d) { d.erase("campaign"); }, {"/campaign", "campaign section"}},
  };
  for (const auto& c : cases) {
    json doc = good_document();
    c.edit(doc);
    const std::string message = error_of(doc);
    INFO(c.what << ": " << message);
    REQUIRE_FALSE(message.empty());
    CHECK(message.find("bad.json") != std::string::npos);
    for (const auto& fragment : c.expected) CHECK(message.find(fragment) != std::string::npos);
  }
}

TEST_CASE("campaign/snapshots sets every run's snapshot interval", "[config][snapshots]") {
  // t_end 1 s, a history sample every 0.02 s (good_document's controls).
  const auto interval_for = [](const char* choice) {
    json doc = good_document();
    doc["campaign"]["snapshots"] = choice;
    const auto config = campaign_config_from_json(doc, "campaign.json");
    CHECK(config.snapshots == choice);
    // Every run's spec carries it, whatever its parameters.
    const auto spec = deflect::campaign::make_run_spec(config, {50.0, 2e4, 3e5, 0.25});
    return spec.at(json::json_pointer("/controls/snapshot_interval_s")).get<double>();
  };
  CHECK(interval_for("none") == 0.0);
  CHECK(interval_for("final") == 1.0);              // t = 0 and t_end
  CHECK(interval_for("every 10") == Approx(0.2));   // every 10th history sample
  CHECK(interval_for("every 1") == Approx(0.02));
  // Absent: the template's own controls stand.
  json doc = good_document();
  doc["controls"]["snapshot_interval_s"] = 0.5;
  CHECK(campaign_config_from_json(doc, "campaign.json").run_template["controls"]["snapshot_interval_s"] == 0.5);

  for (const char* bad : {"every", "every 0", "every -3", "every 2.5", "every 10x", "sometimes", "Final"}) {
    json refused = good_document();
    refused["campaign"]["snapshots"] = bad;
    INFO(bad);
    const auto message = error_of(refused);
    CHECK(message.find("bad.json: /campaign/snapshots") != std::string::npos);
    CHECK(message.find("\"none\", \"final\" or \"every N\"") != std::string::npos);
  }
  json no_history = good_document();
  no_history["controls"].erase("history_interval_s");
  no_history["campaign"]["snapshots"] = "every 5";
  CHECK(error_of(no_history).find("needs /controls/history_interval_s > 0") != std::string::npos);
}
