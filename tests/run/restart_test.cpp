// In-process runs of the run contract: a run stopped mid-way (as by SIGTERM) and restarted reproduces
// the uninterrupted run's history; the run folder holds what docs/run-contract.md promises.
#include "run_test_support.hpp"

#include "deflect/solver/checkpoint.hpp"
#include "deflect/solver/run.hpp"

#include <catch2/catch.hpp>

#include <iostream>

using namespace deflect;
using namespace deflect::test_run;

namespace {

solver::SolveResult solve_spec(const ScratchDirectory& scratch, const std::string& name, const nlohmann::json& spec,
                               bool restart = false, std::function<bool()> should_stop = {}) {
  const std::string spec_path = scratch.file(name + ".json");
  write_json(spec_path, spec);
  solver::SolveRequest request;
  request.spec_path = spec_path;
  request.out_dir = scratch.file(name);
  request.restart = restart;
  request.should_stop = std::move(should_stop);
  return solver::solve(request, MPI_COMM_WORLD);
}

}  // namespace

TEST_CASE("a run stopped at step 70 and restarted matches the uninterrupted run", "[run][restart]") {
  ScratchDirectory scratch;
  const auto spec = sphere_spec(1.2e-3);
  const auto whole = solve_spec(scratch, "whole", spec);
  REQUIRE(whole.status == solver::RunStatus::finished);
  REQUIRE(whole.exit_code() == 0);

  // Step 70 is not a multiple of the re-partition interval (20) nor of the checkpoint cadence (40):
  // the restart starts from a state in the middle of both cycles.
  long polls = 0;
  const auto stopped = solve_spec(scratch, "split", spec, false, [&polls] { return ++polls == 70; });
  REQUIRE(stopped.status == solver::RunStatus::stopped);
  REQUIRE(stopped.exit_code() == 0);
  const auto stopped_result = read_json(scratch.file("split/result.json"));
  CHECK(stopped_result["status"] == "stopped");
  CHECK(stopped_result["steps"] == 70);
  CHECK(fs::exists(solver::checkpoint_path(scratch.file("split/checkpoint"), 70)));

  const auto resumed = solve_spec(scratch, "split", spec, true);
  REQUIRE(resumed.status == solver::RunStatus::finished);
  CHECK(resumed.result["restarts"] == 1);
  CHECK(resumed.result["steps"] == whole.result["steps"]);

  const auto a = solver::output::read_history_csv(scratch.file("whole/history.h5"));
  const auto b = solver::output::read_history_csv(scratch.file("split/history.h5"));
  const auto h5 = solver::output::read_history(scratch.file("split/history.h5"));
  const auto difference = compare_histories(a, b);
  std::cout << "restart (1 rank -> 1 rank, stop at step 70): " << difference.rows_a << " rows, largest relative "
            << "difference " << difference.worst_relative << " (column " << difference.worst_column << ")\n";
  INFO("rows " << difference.rows_a << " vs " << difference.rows_b << ", worst column " << difference.worst_column);
  CHECK(difference.rows_a > 50);
  CHECK(difference.worst_relative <= 1e-9);
  CHECK(compare_histories(b, h5).worst_relative == 0.0);  // the .h5 and the .csv hold the same rows
  const double dv_whole = whole.result["metrics"]["delta_v_m_s"].get<double>();
  const double dv_resumed = resumed.result["metrics"]["delta_v_m_s"].get<double>();
  std::cout << "  final delta_v " << dv_whole << " vs " << dv_resumed << " m/s\n";
  CHECK(std::abs(dv_whole - dv_resumed) <= 1e-9 * std::abs(dv_whole));
}

TEST_CASE("the run folder holds run.json history checkpoints snapshots and result.json", "[run][folder]") {
  ScratchDirectory scratch;
  auto spec = sphere_spec(4e-4);
  spec["controls"]["snapshot_interval_s"] = 2e-4;
  spec["controls"]["keep_checkpoints"] = 2;
  spec["controls"]["checkpoint_interval_steps"] = 10;
  spec["campaign"] = {{"anything", "ignored by deflect solve"}};
  const auto solved = solve_spec(scratch, "run", spec);
  REQUIRE(solved.status == solver::RunStatus::finished);
  const fs::path dir = scratch.file("run");
  for (const char* name : {"run.json", "history.h5", "history.h5.csv", "result.json", "snapshots/snap_0000.h5",
                           "snapshots/snap_0000.xdmf", "snapshots/snap_0002.h5"})
    CHECK(fs::exists(dir / name));
  // t_end = 2 intervals: snapshots at 0, 1 and 2 intervals, the last one also the closing one (not twice).
  CHECK_FALSE(fs::exists(dir / "snapshots/snap_0003.h5"));
  // keep_checkpoints = 2: only the newest two remain, and no temporary.
  std::size_t checkpoints = 0;
  for (const auto& entry : fs::directory_iterator(dir / "checkpoint")) {
    CHECK(entry.path().string().find(".writing") == std::string::npos);
    checkpoints += entry.path().extension() == ".h5";
  }
  CHECK(checkpoints == 2);

  const auto run_json = read_json((dir / "run.json").string());
  CHECK(run_json["controls"]["keep_checkpoints"] == 2);
  CHECK(run_json["numerics"].contains("cfl"));  // defaults resolved
  CHECK(run_json.contains("campaign"));         // other readers' sections kept

  const auto result = read_json((dir / "result.json").string());
  CHECK(result["status"] == "finished");
  for (const char* key : {"status", "reason", "metrics", "wall_time_s", "particles", "ranks", "steps",
                          "deflect_version"})
    CHECK(result.contains(key));
  for (const char* key : {"delta_v_m_s", "beta", "asteroid_mass_kg", "initial_asteroid_mass_kg", "ejecta_mass_kg",
                          "damaged_mass_fraction", "crater_width_x_m", "crater_width_y_m", "crater_depth_m",
                          "simulated_time_s"})
    CHECK(result["metrics"].contains(key));
  CHECK(result["metrics"]["simulated_time_s"].get<double>() == Approx(4e-4).epsilon(1e-12));

  const auto history = solver::output::read_history_csv((dir / "history.h5").string());
  const std::vector<std::string> expected_first{"time", "delta_v", "beta", "asteroid_mass"};
  REQUIRE(history.names.size() > 4);
  CHECK(std::vector<std::string>(history.names.begin(), history.names.begin() + 4) == expected_first);
  CHECK(std::find(history.names.begin(), history.names.end(), "dt") != history.names.end());
  CHECK(history.rows.back()[0] == Approx(4e-4).epsilon(1e-12));  // the last row is at t_end

  // Momentum bookkeeping of the test problem: the target's momentum gain equals the impactor's loss,
  // so total momentum along o stays at m_imp v_imp (round-off printed).
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(history.names.begin(), history.names.end(), name) - history.names.begin());
  };
  const double p0 = history.rows.front()[column("total_momentum_o")];
  double drift = 0;
  for (const auto& row : history.rows) drift = std::max(drift, std::abs(row[column("total_momentum_o")] - p0) / p0);
  std::cout << "sphere collision: total momentum along o drifts by " << drift << " (relative)\n";
  CHECK(drift < 1e-12);
}

TEST_CASE("extending t_end_s continues a finished run and changing the physics is refused", "[run][restart]") {
  ScratchDirectory scratch;
  auto spec = sphere_spec(3e-4);
  REQUIRE(solve_spec(scratch, "run", spec).status == solver::RunStatus::finished);
  const auto first = solver::output::read_history_csv(scratch.file("run/history.h5"));
  spec["controls"]["t_end_s"] = 5e-4;
  const auto extended = solve_spec(scratch, "run", spec, true);
  REQUIRE(extended.status == solver::RunStatus::finished);
  CHECK(extended.result["metrics"]["simulated_time_s"].get<double>() == Approx(5e-4).epsilon(1e-12));
  const auto second = solver::output::read_history_csv(scratch.file("run/history.h5"));
  REQUIRE(second.rows.size() > first.rows.size());
  // The first segment's rows are kept as they were, and time goes on increasing.
  for (std::size_t r = 0; r < first.rows.size(); ++r) {
    INFO("row " << r);
    CHECK(second.rows[r][0] == first.rows[r][0]);
    CHECK(second.rows[r][1] == first.rows[r][1]);
  }
  for (std::size_t r = 1; r < second.rows.size(); ++r) CHECK(second.rows[r][0] > second.rows[r - 1][0]);

  spec["problem"]["spacing_m"] = 0.25;
  CHECK_THROWS_WITH(solve_spec(scratch, "run", spec, true),
                    Catch::Contains("/problem/spacing_m") && Catch::Contains("only /controls may change"));
}
