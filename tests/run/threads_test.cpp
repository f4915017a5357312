// Threads inside a rank: the demo impact (full solid physics) at a size where every pair sweep and
// per-particle pass splits over threads. Two runs at 2 threads are bit-identical; 1 and 2 threads
// agree to round-off (the thread count changes only how the partial sums are associated); a run
// stopped and restarted at 2 threads reproduces the uninterrupted 2-thread history.
#include "run_test_support.hpp"

#include "deflect/solver/checkpoint.hpp"
#include "deflect/solver/pair_loop.hpp"
#include "deflect/solver/parallel.hpp"
#include "deflect/solver/run.hpp"

#include <catch2/catch.hpp>

#include <fstream>
#include <iostream>

using namespace deflect;
using namespace deflect::test_run;

namespace {

nlohmann::json threaded_demo_spec() {
  std::ifstream in(std::string(DEFLECT_SOURCE_DIR) + "/configs/demo.json");
  nlohmann::json spec = nlohmann::json::parse(in);
  spec.erase("campaign");
  spec.erase("truth");
  auto& shape = spec["problem"]["shape"]["file"];
  shape = std::string(DEFLECT_SOURCE_DIR) + "/" + shape.get<std::string>();
  // Finer than the demo, so that the per-particle passes (2,048 particles a thread) split too.
  spec["problem"]["resolution"] = {{"spacing_at_impact_m", 0.27}, {"shell_ratio", 1.08}, {"max_spacing_m", 0.7}};
  spec["controls"] = {{"t_end_s", 0.8e-3}, {"history_interval_s", 2.5e-5}, {"seed", 1}, {"checkpoint_interval_steps", 25}};
  return spec;
}

solver::SolveResult solve_with_threads(const ScratchDirectory& scratch, const std::string& name, int threads,
                                       bool restart = false, std::function<bool()> should_stop = {}) {
  const std::string spec_path = scratch.file("spec.json");
  if (!fs::exists(spec_path)) write_json(spec_path, threaded_demo_spec());
  solver::set_threads(threads);
  solver::SolveRequest request;
  request.spec_path = spec_path;
  request.out_dir = scratch.file(name);
  request.restart = restart;
  request.should_stop = std::move(should_stop);
  auto result = solver::solve(request, MPI_COMM_WORLD);
  solver::set_threads(1);
  return result;
}

}  // namespace

TEST_CASE("threads: 2 threads repeat bit for bit, agree with 1 thread to round-off, and restart identically",
          "[run][threads]") {
  ScratchDirectory scratch;
  const auto one = solve_with_threads(scratch, "one", 1);
  const auto two = solve_with_threads(scratch, "two", 2);
  const auto again = solve_with_threads(scratch, "again", 2);
  REQUIRE(one.status == solver::RunStatus::finished);
  REQUIRE(two.status == solver::RunStatus::finished);
  REQUIRE(again.status == solver::RunStatus::finished);
  const long particles = one.result["particles"];
  std::cout << "threads test: " << particles << " particles, " << one.result["steps"] << " steps\n";
  CHECK(particles >= 2048);  // every per-particle pass splits over 2 threads (2,048 a thread)

  const auto h1 = solver::output::read_history_csv(scratch.file("one/history.h5"));
  const auto h2 = solver::output::read_history_csv(scratch.file("two/history.h5"));
  const auto h2b = solver::output::read_history_csv(scratch.file("again/history.h5"));
  const auto repeat = compare_histories(h2, h2b);
  const auto across = compare_histories(h1, h2);
  std::cout << "  2 vs 2 threads: largest relative difference " << repeat.worst_relative << " (" << repeat.worst_column
            << ")\n  1 vs 2 threads: largest relative difference " << across.worst_relative << " ("
            << across.worst_column << ")\n";
  CHECK(repeat.rows_a > 20);
  CHECK(repeat.worst_relative == 0.0);
  CHECK(across.worst_relative < 1e-10);
  const double dv1 = one.result["metrics"]["delta_v_m_s"], dv2 = two.result["metrics"]["delta_v_m_s"];
  std::cout << "  delta_v 1 thread " << dv1 << ", 2 threads " << dv2 << " m/s, relative difference "
            << std::abs(dv1 - dv2) / std::abs(dv1) << "\n";
  CHECK(std::abs(dv1 - dv2) <= 1e-10 * std::abs(dv1));

  // Stop at step 30 (between checkpoints at 25 and 50), restart, all at 2 threads. The stop writes
  // a checkpoint at step 30, off the cadence: the resumed run rebuilds its pair list there and the
  // uninterrupted one does not, so sums are associated differently (round-off, as at 1 thread).
  long polls = 0;
  const auto stopped = solve_with_threads(scratch, "split", 2, false, [&polls] { return ++polls == 30; });
  REQUIRE(stopped.status == solver::RunStatus::stopped);
  // The same stop, then the step-30 checkpoint removed: the run resumes from the cadence checkpoint
  // at step 25, as after a kill -9, and must repeat the uninterrupted history bit for bit.
  polls = 0;
  const auto killed = solve_with_threads(scratch, "killed", 2, false, [&polls] { return ++polls == 30; });
  REQUIRE(killed.status == solver::RunStatus::stopped);
  REQUIRE(fs::remove(solver::checkpoint_path(scratch.file("killed/checkpoint"), 30)));
  REQUIRE(fs::exists(solver::checkpoint_path(scratch.file("killed/checkpoint"), 25)));

  const auto resumed = solve_with_threads(scratch, "split", 2, true);
  REQUIRE(resumed.status == solver::RunStatus::finished);
  const auto resumed_killed = solve_with_threads(scratch, "killed", 2, true);
  REQUIRE(resumed_killed.status == solver::RunStatus::finished);
  const auto restarted = compare_histories(h2, solver::output::read_history_csv(scratch.file("split/history.h5")));
  const auto from_cadence = compare_histories(h2, solver::output::read_history_csv(scratch.file("killed/history.h5")));
  std::cout << "  restart at 2 threads after a stop at step 30: largest relative difference " << restarted.worst_relative
            << " (" << restarted.worst_column << ")\n  restart at 2 threads from the step-25 checkpoint: "
            << from_cadence.worst_relative << " (" << from_cadence.worst_column << ")\n";
  CHECK(restarted.worst_relative <= 1e-9);  // the bound of the 1-thread restart test
  CHECK(from_cadence.rows_a == from_cadence.rows_b);
  CHECK(from_cadence.worst_relative == 0.0);
}

TEST_CASE("threads: the solid sums through owned ranges give the whole buffers' bits at 2 threads", "[run][threads]") {
  // At this size (2,365 particles, 300 kB of solid sums) the engine takes whole buffers
  // (kWholeBufferBytes); with the limit at 0 it takes the owned ranges with foreign sums, the
  // batched sweep's re-routing included, as on impact3d. With 2 threads the two schemes add the
  // same partial sums in the same order (own + other = other + own), so the runs must be equal.
  ScratchDirectory scratch;
  const auto whole = solve_with_threads(scratch, "whole", 2);
  solver::whole_buffer_limit() = 0;
  const auto ranges = solve_with_threads(scratch, "ranges", 2);
  solver::whole_buffer_limit() = solver::kWholeBufferBytes;
  REQUIRE(whole.status == solver::RunStatus::finished);
  REQUIRE(ranges.status == solver::RunStatus::finished);
  const auto difference = compare_histories(solver::output::read_history_csv(scratch.file("whole/history.h5")),
                                            solver::output::read_history_csv(scratch.file("ranges/history.h5")));
  std::cout << "threads: whole buffers against owned ranges at 2 threads: largest relative difference "
            << difference.worst_relative << " (" << difference.worst_column << ") over " << difference.rows_a << " rows\n";
  CHECK(difference.rows_a > 20);
  CHECK(difference.rows_a == difference.rows_b);
  CHECK(difference.worst_relative == 0.0);
}
