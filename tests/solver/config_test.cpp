#include "deflect/solver/config.hpp"
#include "deflect/solver/simulation.hpp"

#include <catch2/catch.hpp>
#include <unistd.h>

#include <filesystem>
#include <fstream>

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

namespace {

// Writes `text` to a fresh file under the temp folder and reads it with read_json_file.
nlohmann::json read_text_as_json_file(const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("deflect-json-" + std::to_string(::getpid()) + ".json");
  std::ofstream(path, std::ios::binary) << text;
  struct Remove {
    std::filesystem::path p;
    ~Remove() { std::filesystem::remove(p); }
  } remove{path};
  return read_json_file(path.string());
}

}  // namespace

TEST_CASE("read_json_file refuses a key given twice, naming its JSON pointer", "[config][json]") {
  CHECK_THROWS_WITH(read_text_as_json_file(R"({"a": 1, "a": 2})"), Catch::Contains(": /a: the key appears twice"));
  CHECK_THROWS_WITH(read_text_as_json_file(R"({"s": {"t": {"x": 1, "y": 2, "x": 3}}})"), Catch::Contains(": /s/t/x: "));
  CHECK_THROWS_WITH(read_text_as_json_file(R"({"list": [{"k": 1}, [0, {"k": 1, "k": 2}]]})"),
                    Catch::Contains(": /list/1/1/k: "));
  CHECK_THROWS_WITH(read_text_as_json_file(R"({"a/b": {"m~n": 1, "m~n": 2}})"), Catch::Contains(": /a~1b/m~0n: "));
  // The same key in different objects is fine, and the document is built as nlohmann's parser builds it.
  const std::string text = R"({"x": {"k": 1}, "y": {"k": [1, 2.5, "s", null, true, {"k": {}}]}, "z": []})";
  CHECK(read_text_as_json_file(text) == nlohmann::json::parse(text));
}

TEST_CASE("read_json_file gives line and column of syntax errors and of numbers beyond a double", "[config][json]") {
  CHECK_THROWS_WITH(read_text_as_json_file("{\n  \"a\": 1,\n  \"b\": 1e400\n}"),
                    Catch::Contains(": line 3, column ") && Catch::Contains("1e400 is outside the range of a double"));
  CHECK_THROWS_WITH(read_text_as_json_file("{\n  \"a\": 1,\n}"), Catch::Contains(": line 3, column 1: not valid JSON"));
  CHECK_THROWS_WITH(read_text_as_json_file(""), Catch::Contains(": the file is empty"));
  CHECK_THROWS_WITH(read_json_file(std::filesystem::temp_directory_path().string()), Catch::Contains("is a folder"));
}
