// Individual time steps (numerics.time_bins) on the coarse inverse test, the graded impact target
// they exist for: the same ΔV as the global step within a stated tolerance, total momentum kept to
// round-off, the energy drift beside the global step's, less work, a restart from a cadence checkpoint that repeats the uninterrupted history bit for bit, and 2 threads that repeat bit for bit and agree with 1 thread to round-off.
#include "run_test_support.hpp"

#include "deflect/solver/checkpoint.hpp"
#include "deflect/solver/parallel.hpp"
#include "deflect/solver/run.hpp"

#include <catch2/catch.hpp>

#include <fstream>
#include <iostream>

using namespace deflect;
using namespace deflect::test_run;

namespace {

nlohmann::json coarse_spec(int max_bins, double t_end_s) {
  std::ifstream in(std::string(DEFLECT_SOURCE_DIR) + "/configs/inverse_test_coarse.json");
  nlohmann::json spec = nlohmann::json::parse(in);
  spec.erase("campaign");
  spec.erase("truth");
  auto& shape = spec["problem"]["shape"]["file"];
  shape = std::string(DEFLECT_SOURCE_DIR) + "/" + shape.get<std::string>();
  spec["numerics"]["time_bins"] = {{"max_bins", max_bins}};
  spec["controls"] = {{"t_end_s", t_end_s}, {"history_interval_s", 1e-4}, {"seed", 1}, {"checkpoint_interval_steps", 4}};
  return spec;
}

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

struct Drift {
  double momentum = 0.0;  // max over rows |p(t) - p(0)| / |p(0)|
  double energy = 0.0;    // max over rows |E(t) - E(0)| / E(0)
};

Drift drift_of(const solver::output::HistoryData& history) {
  auto column = [&](const std::string& name) {
    for (std::size_t c = 0; c < history.names.size(); ++c)
      if (history.names[c] == name) return c;
    throw std::runtime_error("history has no column " + name);
  };
  const std::size_t px = column("momentum_x"), py = column("momentum_y"), pz = column("momentum_z");
  const std::size_t energy = column("total_energy");
  const auto& first = history.rows.front();
  const Eigen::Vector3d p0(first[px], first[py], first[pz]);
  Drift d;
  for (const auto& row : history.rows) {
    d.momentum = std::max(d.momentum, (Eigen::Vector3d(row[px], row[py], row[pz]) - p0).norm() / p0.norm());
    d.energy = std::max(d.energy, std::abs(row[energy] - first[energy]) / first[energy]);
  }
  return d;
}

}  // namespace

TEST_CASE("time bins: the coarse inverse test keeps its answer and its momentum with less work", "[run][time-bins]") {
  ScratchDirectory scratch;
  const double t_end = 1.5e-3;
  const auto global = solve_spec(scratch, "global", coarse_spec(0, t_end));
  const auto binned = solve_spec(scratch, "binned", coarse_spec(4, t_end));
  REQUIRE(global.status == solver::RunStatus::finished);
  REQUIRE(binned.status == solver::RunStatus::finished);
  const double dv_global = global.result["metrics"]["delta_v_m_s"], dv_binned = binned.result["metrics"]["delta_v_m_s"];
  const double updates_global = global.result["particle_updates"], updates_binned = binned.result["particle_updates"];
  const auto drift_global = drift_of(solver::output::read_history_csv(scratch.file("global/history.h5")));
  const auto drift_binned = drift_of(solver::output::read_history_csv(scratch.file("binned/history.h5")));
  const double dv_difference = std::abs(dv_binned - dv_global) / std::abs(dv_global);
  std::cout << "time bins, coarse inverse test to " << t_end << " s:\n"
            << "  global step: " << global.result["steps"] << " steps, " << updates_global << " particle updates, dV "
            << dv_global << " m/s, momentum drift " << drift_global.momentum << ", energy drift " << drift_global.energy
            << "\n  4 bins:      " << binned.result["steps"] << " base steps, " << binned.result["substeps"]
            << " sub-steps, " << updates_binned << " particle updates (" << updates_global / updates_binned
            << "x fewer), dV " << dv_binned << " m/s (relative difference " << dv_difference << "), momentum drift "
            << drift_binned.momentum << ", energy drift " << drift_binned.energy << "\n";
  CHECK(updates_global / updates_binned >= 4.0);
  CHECK(dv_difference <= 1e-3);  // measured 3.6e-5
  // Each pair's impulse goes to both members at once (the finer one's sync points): momentum is
  // kept to round-off, as with the global step (the bound was 1e-4 of the impactor's).
  CHECK(drift_global.momentum <= 1e-12);
  CHECK(drift_binned.momentum <= 1e-12);
  CHECK(drift_binned.energy <= 5e-4);  // measured 1.1e-4; the global step's 3.3e-4
}

TEST_CASE("time bins: a restart from a cadence checkpoint repeats the uninterrupted history bit for bit",
          "[run][time-bins]") {
  ScratchDirectory scratch;
  const auto spec = coarse_spec(4, 0.8e-3);
  const auto whole = solve_spec(scratch, "whole", spec);
  REQUIRE(whole.status == solver::RunStatus::finished);
  // Stop after step 6 (checkpoints every 4 steps), drop the stop's own checkpoint: the run resumes
  // from step 4, as after a kill -9.
  long polls = 0;
  const auto stopped = solve_spec(scratch, "killed", spec, false, [&polls] { return ++polls == 6; });
  REQUIRE(stopped.status == solver::RunStatus::stopped);
  REQUIRE(fs::remove(solver::checkpoint_path(scratch.file("killed/checkpoint"), 6)));
  REQUIRE(fs::exists(solver::checkpoint_path(scratch.file("killed/checkpoint"), 4)));
  const auto resumed = solve_spec(scratch, "killed", spec, true);
  REQUIRE(resumed.status == solver::RunStatus::finished);
  const auto difference = compare_histories(solver::output::read_history_csv(scratch.file("whole/history.h5")),
                                            solver::output::read_history_csv(scratch.file("killed/history.h5")));
  std::cout << "time bins restart: " << difference.rows_a << " rows, largest relative difference "
            << difference.worst_relative << " (" << difference.worst_column << ")\n";
  CHECK(difference.rows_a > 4);
  CHECK(difference.rows_a == difference.rows_b);
  CHECK(difference.worst_relative == 0.0);
}

// The time-binned step's own passes run on threads: the limiter's pass over the pair list (per-thread
// demands merged by max, exact), the pair exchange (per-thread impulse sums added in thread order:
// round-off) and the per-particle passes of the sub-steps. The coarse set-up has 4,810 particles
// (more than 2,048 a thread) and 228,232 listed pairs at the first sub-step (more than 8,192 a
// thread), so each of them splits over 2 threads. On this set-up the 2-thread history happens to
// equal the 1-thread one bit for bit.
TEST_CASE("time bins: 2 threads repeat bit for bit, agree with 1 thread to round-off and keep momentum",
          "[run][time-bins][threads]") {
  ScratchDirectory scratch;
  const auto spec = coarse_spec(4, 0.8e-3);
  const auto one = solve_spec(scratch, "one", spec);
  solver::set_threads(2);
  const auto two = solve_spec(scratch, "two", spec);
  const auto again = solve_spec(scratch, "again", spec);
  solver::set_threads(1);
  REQUIRE(one.status == solver::RunStatus::finished);
  REQUIRE(two.status == solver::RunStatus::finished);
  REQUIRE(again.status == solver::RunStatus::finished);
  const auto history_one = solver::output::read_history_csv(scratch.file("one/history.h5"));
  const auto history_two = solver::output::read_history_csv(scratch.file("two/history.h5"));
  const auto repeat = compare_histories(history_two, solver::output::read_history_csv(scratch.file("again/history.h5")));
  const auto across = compare_histories(history_one, history_two);
  const auto drift_two = drift_of(history_two);
  std::cout << "time bins, 2 threads: " << two.result["substeps"] << " sub-steps (1 thread: " << one.result["substeps"]
            << "); repeat: largest relative difference " << repeat.worst_relative << "; against 1 thread "
            << across.worst_relative << " (" << across.worst_column << "); momentum drift " << drift_two.momentum << "\n";
  CHECK(two.result["threads"] == 2);
  CHECK(two.result["substeps"] == one.result["substeps"]);  // the bins do not depend on the split
  CHECK(repeat.rows_a > 4);
  CHECK(repeat.worst_relative == 0.0);
  CHECK(across.rows_a == across.rows_b);
  CHECK(across.worst_relative < 1e-10);
  CHECK(drift_two.momentum <= 1e-12);
}
