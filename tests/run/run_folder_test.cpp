// The run folder under hostile conditions: a fresh run deletes only the files deflect wrote, a restart
// passes over a checkpoint it cannot read, and a run whose diagnostics stop being numbers fails.
#include "run_test_support.hpp"

#include "deflect/solver/checkpoint.hpp"
#include "deflect/solver/config.hpp"
#include "deflect/solver/run.hpp"

#include <catch2/catch.hpp>

#include <fstream>
#include <iostream>
#include <sstream>

using namespace deflect;
using namespace deflect::test_run;

namespace {

solver::SolveResult solve_into(const std::string& spec_path, const std::string& out, bool restart = false) {
  solver::SolveRequest request;
  request.spec_path = spec_path;
  request.out_dir = out;
  request.restart = restart;
  return solver::solve(request, MPI_COMM_WORLD);
}

void write_text(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

std::string text_of(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

}  // namespace

TEST_CASE("a fresh run replaces deflect's own files and refuses to delete anyone else's", "[run][run_folder]") {
  ScratchDirectory scratch;
  auto spec = sphere_spec(2e-4);
  spec["controls"]["snapshot_interval_s"] = 1e-4;
  const std::string spec_path = scratch.file("spec.json");
  write_json(spec_path, spec);
  const fs::path out = scratch.file("out");
  REQUIRE(solve_into(spec_path, out.string()).status == solver::RunStatus::finished);
  REQUIRE(fs::exists(out / "snapshots" / "snap_0000.h5"));
  REQUIRE(fs::exists(out / "snapshots" / "snap_0000.xdmf"));
  REQUIRE(solver::newest_checkpoint((out / "checkpoint").string(), MPI_COMM_WORLD).has_value());

  // Every file there is deflect's own: a second fresh run replaces them.
  write_text(out / "checkpoint" / "ckpt_0000000077.h5.writing", "a killed writer's temporary");
  REQUIRE(solve_into(spec_path, out.string()).status == solver::RunStatus::finished);
  CHECK_FALSE(fs::exists(out / "checkpoint" / "ckpt_0000000077.h5.writing"));

  // The reproduction: a picture in snapshots/ and notes in checkpoint/.
  for (const auto& [mine, content] : {std::pair{"snapshots/IMG_0001.jpg", "x"}, std::pair{"checkpoint/notes.md", "y"}}) {
    INFO(mine);
    write_text(out / mine, content);
    const auto history_before = text_of(out / "history.h5.csv");
    try {
      solve_into(spec_path, out.string());
      FAIL("the run started");
    } catch (const solver::ConfigError& e) {
      CHECK_THAT(e.what(), Catch::Contains((out / mine).string()) && Catch::Contains("not a file deflect wrote"));
    }
    CHECK(text_of(out / mine) == content);
    CHECK(text_of(out / "history.h5.csv") == history_before);  // nothing of the old run was deleted either
    CHECK(fs::exists(out / "snapshots" / "snap_0000.h5"));
    fs::remove(out / mine);
  }
}

TEST_CASE("a restart passes over a newer checkpoint it cannot read, saying so", "[run][run_folder][restart]") {
  ScratchDirectory scratch;
  auto spec = sphere_spec(2e-4);
  const std::string spec_path = scratch.file("spec.json");
  write_json(spec_path, spec);
  const fs::path out = scratch.file("out");
  const auto first = solve_into(spec_path, out.string());
  REQUIRE(first.status == solver::RunStatus::finished);
  const std::string junk = solver::checkpoint_path((out / "checkpoint").string(), 999999);
  write_text(junk, "not a checkpoint");

  spec["controls"]["t_end_s"] = 3e-4;
  write_json(spec_path, spec);
  std::ostringstream err;
  auto* old_err = std::cerr.rdbuf(err.rdbuf());
  const auto resumed = solve_into(spec_path, out.string(), true);
  std::cerr.rdbuf(old_err);
  INFO(err.str());
  REQUIRE(resumed.status == solver::RunStatus::finished);
  CHECK(resumed.result["restarts"] == 1);
  CHECK(resumed.result["steps"].get<long>() > first.result["steps"].get<long>());
  CHECK_THAT(err.str(), Catch::Contains("skipping checkpoint " + junk) &&
                            Catch::Contains("restarting from " + (out / "checkpoint").string()));
  CHECK(text_of(junk) == "not a checkpoint");  // left where it was
}

// The reproduction just below the speed bound: configs/demo_tiny.json at 2.9e6 m/s blows its
// target apart until ΔV = p / M is 0 / 0 (measured: at t = 4.4 ms, step 62,720, 3.7 s). Before, the run
// "finished" with ΔV null; now it fails, naming the diagnostic, and the history keeps only numbers.
TEST_CASE("a run whose diagnostics stop being numbers fails with the reason", "[run][run_folder][nonfinite]") {
  ScratchDirectory scratch;
  auto spec = read_json(std::string(DEFLECT_SOURCE_DIR) + "/configs/demo_tiny.json");
  auto& shape = spec["problem"]["shape"]["file"];
  shape = std::string(DEFLECT_SOURCE_DIR) + "/" + shape.get<std::string>();
  spec["impactor"]["velocity_m_s"] = {0.0, -2.9e6, 0.0};
  const std::string spec_path = scratch.file("fast.json");
  write_json(spec_path, spec);
  const auto solved = solve_into(spec_path, scratch.file("out"));
  CHECK(solved.status == solver::RunStatus::failed);
  CHECK(solved.exit_code() == 3);
  CHECK_THAT(solved.reason, Catch::Contains("diagnostic '") && Catch::Contains("' is not finite"));
  const auto result = read_json(scratch.file("out/result.json"));
  CHECK(result["status"] == "failed");
  CHECK(result["reason"] == solved.reason);
  const auto history = solver::output::read_history_csv(scratch.file("out/history.h5"));
  REQUIRE(history.rows.size() > 1);
  std::size_t not_finite = 0;
  for (const auto& row : history.rows) not_finite += std::count_if(row.begin(), row.end(), [](double v) { return !std::isfinite(v); });
  CHECK(not_finite == 0);
}
