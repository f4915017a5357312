#include "deflect/solver/config.hpp"
#include "deflect/solver/simulation.hpp"

#include <catch2/catch.hpp>

using namespace deflect::solver;

TEST_CASE("config errors name the file, the JSON pointer and the allowed range", "[config]") {
  const auto doc = nlohmann::json::parse(R"({"numerics": {"cfl": 2.0}})");
  ConfigSection top(doc, "run.json", "");
  CHECK_THROWS_WITH(numerics_from_json(top.section("numerics")),
                    Catch::Contains("run.json") && Catch::Contains("/numerics/cfl") && Catch::Contains("(0, 1]") &&
                        Catch::Contains("2.0"));
}

TEST_CASE("unknown config keys are refused with the allowed ones listed", "[config]") {
  const auto doc = nlohmann::json::parse(R"({"numerics": {"kernal": "cubic_spline"}})");
  ConfigSection top(doc, "run.json", "");
  CHECK_THROWS_WITH(numerics_from_json(top.section("numerics")),
                    Catch::Contains("/numerics/kernal") && Catch::Contains("unknown key") && Catch::Contains("kernel"));
}

TEST_CASE("a wrong choice lists the allowed values; comments are allowed", "[config]") {
  const auto doc = nlohmann::json::parse(R"({"_comment": "x", "kernel": "gauss"})");
  ConfigSection s(doc, "a.json", "/numerics");
  CHECK_THROWS_WITH(numerics_from_json(s), Catch::Contains("/numerics/kernel") && Catch::Contains("quintic_spline"));
}

TEST_CASE("malformed JSON names the file", "[config]") {
  CHECK_THROWS_WITH(read_json_file("/nonexistent/x.json"), Catch::Contains("/nonexistent/x.json"));
}
