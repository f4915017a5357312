// A bad run spec is refused before the run folder is touched, naming the file, the JSON pointer and
// what was expected.
#include "run_test_support.hpp"

#include "deflect/solver/config.hpp"
#include "deflect/solver/run.hpp"
#include "deflect/solver/run_spec.hpp"

#include <catch2/catch.hpp>

using namespace deflect;
using namespace deflect::test_run;

namespace {

std::string refusal(const ScratchDirectory& scratch, const nlohmann::json& spec) {
  const std::string path = scratch.file("bad.json");
  write_json(path, spec);
  solver::SolveRequest request;
  request.spec_path = path;
  request.out_dir = scratch.file("out");
  try {
    solver::solve(request, MPI_COMM_WORLD);
  } catch (const solver::ConfigError& error) {
    CHECK_FALSE(fs::exists(scratch.file("out")));  // nothing written
    return error.what();
  }
  FAIL("the spec was accepted");
  return {};
}

}  // namespace

TEST_CASE("bad run specs are refused with file and pointer and range", "[run][spec]") {
  ScratchDirectory scratch;
  auto spec = sphere_spec();

  auto unknown_section = spec;
  unknown_section["controlz"] = nlohmann::json::object();
  CHECK_THAT(refusal(scratch, unknown_section), Catch::Contains("bad.json: /controlz: unknown key"));

  auto no_end = spec;
  no_end["controls"].erase("t_end_s");
  CHECK_THAT(refusal(scratch, no_end), Catch::Contains("/controls/t_end_s: expected a number (required)"));

  auto unknown_control = spec;
  unknown_control["controls"]["t_ned_s"] = 1.0;
  CHECK_THAT(refusal(scratch, unknown_control), Catch::Contains("/controls") && Catch::Contains("t_ned_s"));

  auto negative_interval = spec;
  negative_interval["controls"]["history_interval_s"] = -1.0;
  CHECK_THAT(refusal(scratch, negative_interval), Catch::Contains("/controls/history_interval_s"));

  auto bad_numerics = spec;
  bad_numerics["numerics"]["cfl"] = 2.0;
  CHECK_THAT(refusal(scratch, bad_numerics), Catch::Contains("/numerics/cfl: expected a number in (0, 1]"));

  auto bad_type = spec;
  bad_type["problem"]["type"] = "sphere";
  CHECK_THAT(refusal(scratch, bad_type), Catch::Contains("/problem/type"));

  auto bad_material = spec;
  bad_material["target"]["material"]["eos"]["type"] = "tilotson";
  CHECK_THAT(refusal(scratch, bad_material), Catch::Contains("/target/material/eos"));
}

TEST_CASE("campaign and truth and description and _keys are ignored and the damage seed defaults to controls/seed",
          "[run][spec]") {
  auto spec = sphere_spec();
  spec["campaign"] = {{"seed", 3}};
  spec["truth"] = {{"delta_v_m_s", -0.02}};
  spec["_note"] = "x";
  spec["target"]["material"]["damage"] = {{"model", "weibull"}};
  spec["controls"]["seed"] = 42;
  const auto parsed = solver::run_spec_from_json(spec, "spec.json", ".");
  CHECK(parsed.controls.seed == 42u);
  CHECK(parsed.document["target"]["material"]["damage"]["seed"] == 42);
  CHECK(parsed.resolved().contains("campaign"));
  CHECK(parsed.controls.history_interval_s == Approx(2e-5));
}

TEST_CASE("a restart accepts a checkpoint written before a numerics key existed, and refuses a real change",
          "[run][spec][restart]") {
  nlohmann::json document = {{"problem", {{"type", "sphere_collision"}}}, {"controls", {{"t_end_s", 1e-3}}}};
  const auto resolved = solver::run_spec_from_json(document, "spec.json", ".").resolved();
  // What an older binary stored: the same numerics without the key added since (here the energy check).
  nlohmann::json older = resolved;
  REQUIRE(older["numerics"].contains("max_energy_growth"));
  older["numerics"].erase("max_energy_growth");
  CHECK(solver::restart_spec_difference(older, resolved, "ckpt.h5").empty());
  CHECK(solver::restart_spec_difference(resolved, resolved, "ckpt.h5").empty());
  // A value that differs is still refused, with its pointer.
  nlohmann::json other = older;
  other["numerics"]["cfl"] = 0.1;
  CHECK(solver::restart_spec_difference(other, resolved, "ckpt.h5") == "/numerics/cfl");
  nlohmann::json moved = resolved;
  moved["problem"]["type"] = "sphere_plate";
  CHECK(solver::restart_spec_difference(moved, resolved, "ckpt.h5") == "/problem/type");
}
