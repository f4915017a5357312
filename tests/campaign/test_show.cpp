// `deflect show` on a real (tiny) impact run: the snapshots carry the ejecta flag the history's
// ejecta mass counts, the run writes the snapshots `estimate_run` predicts (and of the size it
// measures), and the command draws the asked field at the nearest snapshot or says why not.
#include "campaign_test_support.hpp"

#include "deflect/campaign/config.hpp"
#include "deflect/campaign/cost.hpp"
#include "deflect/campaign/slice.hpp"
#include "deflect/solver/output.hpp"
#include "deflect/solver/run_estimate.hpp"

#include <catch2/catch.hpp>

#include <regex>

using namespace deflect;
using deflect::test::run_process;
using deflect::test::TempDir;
namespace fs = std::filesystem;

namespace {

// configs/demo_tiny.json cut to 2 ms, a snapshot every 1 ms: t = 0, 1, 2 ms.
nlohmann::json tiny_spec() {
  auto spec = test::read_json(fs::path(DEFLECT_SOURCE_DIR) / "configs" / "demo_tiny.json");
  spec["problem"]["shape"]["file"] = (fs::path(DEFLECT_SOURCE_DIR) / spec["problem"]["shape"]["file"].get<std::string>()).string();
  spec["controls"]["t_end_s"] = 0.002;
  spec["controls"]["snapshot_interval_s"] = 0.001;
  return spec;
}

test::ProcessResult run_deflect(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> argv{DEFLECT_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_process(argv, {"OMPI_ALLOW_RUN_AS_ROOT=1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1"}, log, -1.0, 300.0);
}

}  // namespace

TEST_CASE("deflect show draws a tiny impact run; its snapshots are what estimate_run predicts", "[show][slice]") {
  TempDir dir("show");
  const auto spec = tiny_spec();
  test::write_json(dir.path() / "run.json", spec);
  const auto run_dir = dir.path() / "run";
  const auto solved = run_deflect({"solve", (dir.path() / "run.json").string(), "--out", run_dir.string()}, dir.path() / "solve.log");
  INFO(solved.output);
  REQUIRE(solved.exit_code == 0);

  // The snapshots: one per interval from t = 0 and none twice at the end.
  const auto snapshots = campaign::list_snapshots(run_dir.string());
  REQUIRE(snapshots.size() == 3);
  CHECK(snapshots.front().time_s == 0.0);
  CHECK(snapshots.back().time_s == Approx(0.002).epsilon(1e-9));
  const auto estimate = solver::estimate_run(spec, (dir.path() / "run.json").string(), dir.path().string(),
                                             (dir.path() / "scratch").string(), 20);
  CHECK(estimate.snapshots == 3);
  // The step count from the first 20 steps' mean dt against the run's own (result.json "steps").
  const long steps = test::read_json(run_dir / "result.json").at("steps").get<long>();
  std::cout << "show: estimated " << estimate.steps() << " steps from the first " << estimate.benchmark_steps
            << " (mean dt " << estimate.benchmark_dt_s << " s); the run took " << steps << "\n";
  CHECK(estimate.benchmark_steps == 20);
  CHECK(estimate.steps() > 0.5 * static_cast<double>(steps));
  CHECK(estimate.steps() < 2.0 * static_cast<double>(steps));
  CHECK(estimate.core_seconds() > 0.0);
  CHECK(solver::snapshot_count(0.0025, 0.001) == 4);  // 0, 1, 2 ms and the closing one at 2.5 ms
  CHECK(solver::snapshot_count(0.002, 0.0) == 0);
  const auto written = static_cast<double>(fs::file_size(snapshots.front().h5_path) +
                                           fs::file_size(solver::output::xdmf_path_for(snapshots.front().h5_path)));
  std::cout << "show: estimate " << estimate.particles << " particles, " << estimate.snapshot_bytes << " B per snapshot; the run's first: "
            << written << " B\n";
  CHECK(static_cast<double>(estimate.snapshot_bytes) == Approx(written).epsilon(0.02));

  // The ejecta flag is the classification behind the history's ejecta mass: same step, same sum.
  const auto last = solver::output::read_snapshot(snapshots.back().h5_path);
  CHECK(static_cast<std::int64_t>(last.ids.size()) == estimate.particles);
  const auto& flags = last.int_field("ejecta");
  const auto& mass = last.field("mass");
  double ejecta_mass = 0.0;
  for (std::size_t i = 0; i < flags.size(); ++i) ejecta_mass += flags[i] == 1 ? mass[i] : 0.0;
  const auto history = solver::output::read_history_csv((run_dir / "history.h5").string());
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(history.names.begin(), history.names.end(), name) - history.names.begin());
  };
  const auto& final_row = history.rows.back();
  REQUIRE(final_row[column("time")] == last.time);
  std::cout << "show: ejecta mass " << ejecta_mass << " kg in the snapshot, " << final_row[column("ejecta_mass")]
            << " kg in the history\n";
  CHECK(ejecta_mass == Approx(final_row[column("ejecta_mass")]).epsilon(1e-12));

  // The command: the snapshot nearest 0.0011 s is the 1 ms one.
  const auto svg_path = dir.path() / "slice.svg";
  const auto shown = run_deflect({"show", run_dir.string(), "--field", "damage", "--time", "0.0011", "-o", svg_path.string()},
                             dir.path() / "show.log");
  INFO(shown.output);
  REQUIRE(shown.exit_code == 0);
  CHECK(shown.output.find("snap_0001.h5") != std::string::npos);
  CHECK(shown.output.find("nearest shown") != std::string::npos);
  const std::string svg = [&] {
    std::ifstream in(svg_path);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }();
  CHECK(svg.rfind("<?xml", 0) == 0);
  CHECK(svg.find("data-field=\"damage\"") != std::string::npos);
  std::smatch marks;
  REQUIRE(std::regex_search(svg, marks, std::regex(R"re(data-marks="(\d+)")re")));
  CHECK(std::stoi(marks[1]) > 10);

  for (const char* field : {"porosity", "speed", "ejecta", "pressure"}) {
    const auto other = run_deflect({"show", run_dir.string(), "--field", field, "-o", (dir.path() / "other.svg").string()},
                               dir.path() / (std::string(field) + ".log"));
    INFO(other.output);
    CHECK(other.exit_code == 0);
  }
  const auto bad_field = run_deflect({"show", run_dir.string(), "--field", "nonsense"}, dir.path() / "bad.log");
  CHECK(bad_field.exit_code == 2);
  CHECK(bad_field.output.find("fields: damage, porosity, distension, speed, ejecta") != std::string::npos);
  fs::create_directories(dir.path() / "empty");
  const auto empty = run_deflect({"show", (dir.path() / "empty").string()}, dir.path() / "empty.log");
  CHECK(empty.exit_code == 2);
  CHECK(empty.output.find("no snapshots") != std::string::npos);
}

TEST_CASE("campaign new prints the disk cost per run of the campaign's snapshots", "[show][snapshots]") {
  TempDir dir("show-new");
  // configs/demo.json keeps "every 25" history samples of 0.2 ms over 10 ms: t = 0, 5 and 10 ms.
  const auto created = run_deflect({"campaign", "new", std::string(DEFLECT_SOURCE_DIR) + "/configs/demo.json", "--db",
                                    (dir.path() / "demo.sqlite").string()},
                                   dir.path() / "new.log");
  INFO(created.output);
  REQUIRE(created.exit_code == 0);
  std::smatch line;
  REQUIRE(std::regex_search(created.output, line,
                            std::regex(R"re(disk per run: (\d+) snapshots x (\d+) KiB = (\d+) KiB \((\d+) particles; campaign/snapshots "every 25")re")));
  CHECK(std::stoi(line[1]) == 3);
  const int per_snapshot = std::stoi(line[2]), total = std::stoi(line[3]), particles = std::stoi(line[4]);
  CHECK(std::abs(total - 3 * per_snapshot) <= 3);  // each rounded up to whole KiB
  // The planning table: the phases' run budget (as campaign new books it) × the measured run cost.
  const auto config = campaign::load_campaign_config(std::string(DEFLECT_SOURCE_DIR) + "/configs/demo.json");
  const auto plan = campaign::cost_plan(config, 3600.0);
  std::smatch cost;
  REQUIRE(std::regex_search(created.output, cost, std::regex(R"re(expected cost: (\d+) to (\d+) runs x ([0-9.e+-]+) core-h = )re")));
  CHECK(std::stoi(cost[1]) == plan.runs_min);
  CHECK(std::stoi(cost[2]) == plan.runs_max);
  // The demo's 11 scans: 24 random runs, 3 surrogate scans of 6 to 8 runs, 4 of 8, the edge scan of
  // 1 to 14 (batch.min/max; 2 x 7 axes at most), then 2 edge-step scans of 1 to 14: 77 to 122 (it
  // ran 98).
  CHECK(plan.runs_min == 77);
  CHECK(plan.runs_max == 122);
  CHECK(std::stod(cost[3]) > 0.0);
  CHECK(created.output.find("on the launcher's 2 cores (1 per run, 2 runs at a time)") != std::string::npos);
  // About 40 float64 values per particle (the 20 output fields, tensors as 6) and a few KiB of metadata.
  CHECK(per_snapshot * 1024 > particles * 8 * 30);
  CHECK(per_snapshot * 1024 < particles * 8 * 60 + 64 * 1024);
}
