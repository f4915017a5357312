// The shipped configs run: configs/demo_tiny.json end to end in seconds (the full run folder), and a
// stop + restart of it (strength, damage and porosity state all in the checkpoint) matches the
// uninterrupted run. The larger configs are checked for a valid spec and set-up only.
#include "run_test_support.hpp"

#include "deflect/solver/run.hpp"
#include "deflect/solver/run_spec.hpp"

#include <catch2/catch.hpp>

#include <chrono>
#include <iostream>

using namespace deflect;
using namespace deflect::test_run;

namespace {

const std::string config_dir = std::string(DEFLECT_SOURCE_DIR) + "/configs/";

solver::SolveResult solve_config(const std::string& spec_path, const std::string& out, bool restart = false,
                                 std::function<bool()> should_stop = {}) {
  solver::SolveRequest request;
  request.spec_path = spec_path;
  request.out_dir = out;
  request.restart = restart;
  request.should_stop = std::move(should_stop);
  return solver::solve(request, MPI_COMM_WORLD);
}

}  // namespace

TEST_CASE("deflect solve configs/demo_tiny.json runs in seconds and writes the full run folder", "[run][demo]") {
  ScratchDirectory scratch;
  const auto start = std::chrono::steady_clock::now();
  const int status = run_shell("env -i PATH=\"$PATH\" '" + std::string(DEFLECT_BINARY) + "' solve '" + config_dir +
                               "demo_tiny.json' --out '" + scratch.file("demo") + "' > '" + scratch.file("log") + "' 2>&1");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  REQUIRE(status == 0);
  std::cout << "demo_tiny: " << seconds << " s wall\n";
  CHECK(seconds < 30.0);
  for (const char* name : {"run.json", "history.h5", "history.h5.csv", "result.json"})
    CHECK(fs::exists(scratch.path() / "demo" / name));
  CHECK_FALSE(fs::is_empty(scratch.path() / "demo" / "checkpoint"));
  const auto result = read_json(scratch.file("demo/result.json"));
  CHECK(result["status"] == "finished");
  std::cout << "  " << result["particles"] << " particles, " << result["steps"] << " steps, metrics "
            << result["metrics"].dump() << "\n";
  // The impact moves the body against the impactor's direction of travel (-Y), so Delta V < 0; beta > 1
  // means the ejecta added momentum. Mass is conserved between the asteroid and the ejecta.
  const auto& m = result["metrics"];
  CHECK(m["delta_v_m_s"].get<double>() < 0.0);
  CHECK(m["beta"].get<double>() > 1.0);
  const double total = m["asteroid_mass_kg"].get<double>() + m["ejecta_mass_kg"].get<double>();
  const double initial_total = m["initial_asteroid_mass_kg"].get<double>() + 612.0;
  INFO("asteroid + ejecta " << total << " kg vs target + impactor " << initial_total << " kg");
  CHECK(std::abs(total - initial_total) <= 1e-9 * initial_total);
}

TEST_CASE("demo_tiny stopped at step 37 and restarted matches the uninterrupted run", "[run][demo][restart]") {
  ScratchDirectory scratch;
  const std::string spec = config_dir + "demo_tiny.json";
  const auto whole = solve_config(spec, scratch.file("whole"));
  REQUIRE(whole.status == solver::RunStatus::finished);
  long polls = 0;
  const auto stopped = solve_config(spec, scratch.file("split"), false, [&polls] { return ++polls == 37; });
  REQUIRE(stopped.status == solver::RunStatus::stopped);
  const auto resumed = solve_config(spec, scratch.file("split"), true);
  REQUIRE(resumed.status == solver::RunStatus::finished);
  const auto d = compare_histories(solver::output::read_history_csv(scratch.file("whole/history.h5")),
                                   solver::output::read_history_csv(scratch.file("split/history.h5")));
  std::cout << "demo_tiny restart at step 37: " << d.rows_a << " rows, largest relative difference " << d.worst_relative
            << " (column " << d.worst_column << ")\n";
  CHECK(d.rows_a > 20);
  CHECK(d.worst_relative <= 1e-9);
}

TEST_CASE("the shipped run specs parse", "[run][configs]") {
  for (const char* name : {"demo_tiny.json", "inverse_test.json", "inverse_test_coarse.json", "dart_dimorphos.json",
                           "ladder/inverse_test_1m.json", "ladder/inverse_test_50cm.json",
                           "ladder/inverse_test_25cm.json", "ladder/inverse_test_12.5cm.json"}) {
    INFO(name);
    const std::string path = config_dir + name;
    if (!fs::exists(path)) FAIL("missing config " << path);
    const auto spec = solver::load_run_spec(path);
    CHECK(spec.controls.t_end_s > 0.0);
  }
}
