// Resume: interrupted campaigns, kill -9 of the campaign process at chosen and random moments, killed
// solver jobs, torn histories, failed runs. The final database must equal an uninterrupted
// campaign's: the same scans, the same runs with the same parameters, states and ΔV∞.
#include "campaign_test_support.hpp"
#include "model_solver.hpp"

#include "deflect/campaign/campaign.hpp"
#include "deflect/campaign/config.hpp"
#include "deflect/campaign/plan.hpp"
#include "deflect/db/store.hpp"

#include <catch2/catch.hpp>

#include <random>
#include <sstream>

using namespace deflect::campaign;
using deflect::test::TempDir;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

int model_solve(const JobRequest& r, const std::function<bool()>& should_stop) {
  return deflect::test::run_model_solver({(r.run_dir / "run.json").string(), r.run_dir.string(), r.restart}, should_stop);
}

RunOptions inprocess_options(const fs::path& db, int parallel = 1) {
  RunOptions options;
  options.db_path = db.string();
  options.log_style = LogStyle::quiet;
  options.make_launcher = [parallel](const CampaignConfig&) { return make_inprocess_launcher(parallel, model_solve); };
  return options;
}

// A calibrated verdict waits for every run it learns from (plan.hpp runs_calibrating), so each of
// them was stored as settled before the run it taught was stored as stopped. Returns the number of
// calibrated stops checked.
int check_teachers_settled_first(const fs::path& db) {
  auto store = deflect::db::Store::open(db.string(), {.read_only = true});
  const auto record = store.only_campaign();
  const auto config = campaign_config_from_json(record.config, record.config_path);
  const auto runs = store.runs(record.id);
  auto scans = store.scans(record.id);
  std::erase_if(scans, [](const deflect::db::ScanRecord& s) { return s.kind == "rerun"; });
  int calibrated = 0, teachers = 0;
  for (const auto& run : runs) {
    if (run.state != deflect::db::RunState::stopped_early || run.reason.find("forecast in") == std::string::npos) continue;
    ++calibrated;
    const auto taught_by = runs_calibrating(run, scans, runs, overlap_runs_of(config), concurrent_runs_of(config));
    for (const auto& teacher : runs) {
      if (!taught_by.count(teacher.id)) continue;
      ++teachers;
      INFO("run " << run.id << " (stopped at " << *run.ended_at_unix_s << ") taught by run " << teacher.id);
      REQUIRE(teacher.ended_at_unix_s);
      CHECK(*teacher.ended_at_unix_s <= *run.ended_at_unix_s);
    }
  }
  std::cout << "resume: " << calibrated << " calibrated stops; their " << teachers
            << " teachers had all settled before them\n";
  return calibrated;
}

fs::path new_campaign(const TempDir& dir, const std::string& name, const json& doc) {
  fs::create_directories(dir / name);
  const fs::path config = dir / name / "campaign.json";
  deflect::test::write_json(config, doc);
  const fs::path db = dir / name / "campaign.sqlite";
  create_campaign(config.string(), db.string());
  return db;
}

void require_same(const deflect::test::CampaignDigest& a, const deflect::test::CampaignDigest& b) {
  REQUIRE(a.scans.size() == b.scans.size());
  for (std::size_t i = 0; i < a.scans.size(); ++i) CHECK(a.scans[i] == b.scans[i]);
  REQUIRE(a.runs.size() == b.runs.size());
  for (std::size_t i = 0; i < a.runs.size(); ++i) CHECK(a.runs[i] == b.runs[i]);
}

std::vector<std::string> deflect_args(std::vector<std::string> tail) {
  tail.insert(tail.begin(), DEFLECT_BINARY);
  return tail;
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

}  // namespace

namespace {

struct ReplayCheck {
  CampaignSummary reference, last;
  deflect::test::CampaignDigest uninterrupted, interrupted;
  int starts = 0;
};

// Runs `doc` once through and once stopped after a few loop passes again and again; every stop
// ends the in-process jobs at a checkpoint (result.json "stopped"), which the next start continues.
ReplayCheck run_interrupted_and_through(const TempDir& dir, const json& doc) {
  ReplayCheck check;
  const auto reference_db = new_campaign(dir, "reference", doc);
  check.reference = run_campaign(inprocess_options(reference_db));
  REQUIRE(check.reference.complete);
  const auto interrupted_db = new_campaign(dir, "interrupted", doc);
  std::mt19937 rng(5);
  while (check.starts < 60) {
    auto options = inprocess_options(interrupted_db);
    options.max_passes = 4 + static_cast<long>(rng() % 16);
    check.last = run_campaign(options);
    ++check.starts;
    if (check.last.complete) break;
  }
  REQUIRE(check.last.complete);
  check.uninterrupted = deflect::test::digest(reference_db);
  check.interrupted = deflect::test::digest(interrupted_db);
  return check;
}

}  // namespace

TEST_CASE("an interrupted campaign plans and ends exactly as an uninterrupted one", "[resume]") {
  TempDir dir("resume-inprocess");
  auto doc = deflect::test::model_campaign_document(DEFLECT_MODEL_SOLVER);
  doc["model"]["seconds_per_row"] = 0.002;
  const auto check = run_interrupted_and_through(dir, doc);
  const auto& a = check.uninterrupted;
  const auto& b = check.interrupted;
  std::cout << "resume: uninterrupted " << a.runs.size() << " runs in " << a.scans.size() << " scans, "
            << a.total_attempts << " attempts; interrupted " << check.starts << " times: " << b.total_attempts
            << " attempts\n";
  CHECK(check.starts > 3);
  CHECK(b.total_attempts > a.total_attempts);  // the interruptions really cut runs short
  require_same(a, b);
  CHECK(check.reference.stopped_early > 0);
  CHECK(check.last.stopped_early == check.reference.stopped_early);
  CHECK(check.last.successes == check.reference.successes);
}

TEST_CASE("edge-step scans replay on resume: the same probes from the same learned runs", "[resume][edges]") {
  TempDir dir("resume-edge-steps");
  auto doc = deflect::test::model_campaign_document(DEFLECT_MODEL_SOLVER);
  doc["model"]["seconds_per_row"] = 0.002;
  json steps = doc["campaign"]["phases"][1];
  steps["name"] = "edge steps";
  steps["picks"] = "edge_steps";
  steps["scans"] = 3;
  steps["batch"] = {{"min", 1}, {"max", 8}};
  steps.erase("candidates");
  doc["campaign"]["phases"].push_back(steps);
  const auto check = run_interrupted_and_through(dir, doc);
  require_same(check.uninterrupted, check.interrupted);
  int step_scans = 0;
  for (const auto& scan : check.uninterrupted.scans) step_scans += scan.find("edge_steps") != std::string::npos;
  std::cout << "resume with edge steps: " << check.uninterrupted.runs.size() << " runs in "
            << check.uninterrupted.scans.size() << " scans (" << step_scans << " of edge steps), interrupted "
            << check.starts << " times\n";
  CHECK(step_scans >= 1);
  CHECK(check.starts > 3);
}

TEST_CASE("kill -9 of the campaign process while planning, submitting and ingesting, many times", "[resume]") {
  TempDir dir("resume-kill");
  const auto doc = deflect::test::model_campaign_document(DEFLECT_MODEL_SOLVER);
  const auto reference_db = new_campaign(dir, "reference", doc);
  const auto log = dir / "reference.log";
  const auto ref = deflect::test::run_process(deflect_args({"campaign", "run", "--db", reference_db.string(), "--log", "json"}),
                                              {}, log);
  INFO(ref.output);
  REQUIRE(ref.exit_code == 0);
  CHECK(check_teachers_settled_first(reference_db) > 0);

  const auto db = new_campaign(dir, "killed", doc);
  const auto args = deflect_args({"campaign", "run", "--db", db.string(), "--log", "json"});
  const auto out = dir / "killed.log";
  // Chosen moments: a scan computed but not stored, stored; a job started but not recorded,
  // recorded; a result read but not stored, stored.
  const std::vector<std::string> faults = {"plan:1",     "spawn:1",     "submitted:3", "ingest:1", "ingested:2",
                                           "planned:2",  "spawn:4",     "ingest:6",    "plan:3",   "submitted:9",
                                           "ingest:12",  "ingested:15", "spawn:20",    "plan:4"};
  int killed = 0, torn = 0;
  for (const auto& fault : faults) {
    const auto r = deflect::test::run_process(args, {"DEFLECT_CAMPAIGN_FAULT=" + fault}, out);
    if (r.signal == SIGKILL) ++killed;
    if (fault.rfind("ingest:", 0) == 0 && r.signal == SIGKILL) {
      // The solver of the run being ingested may have been killed mid-write too: tear the last line
      // of every ended run's history that is not in the DB yet.
      auto store = deflect::db::Store::open(db.string(), {.read_only = true});
      for (const auto& run : store.runs(store.only_campaign().id)) {
        if (deflect::db::is_final(run.state) || run.run_dir.empty()) continue;
        if (!fs::exists(fs::path(run.run_dir) / "result.json")) continue;
        std::ofstream(fs::path(run.run_dir) / "history.h5.csv", std::ios::app) << "0.123,-0.0";
        ++torn;
      }
    }
  }
  // Random moments.
  std::mt19937 rng(11);
  for (int i = 0; i < 5; ++i) {
    const double after_s = 0.3 + 1.5 * static_cast<double>(rng() % 1000) / 1000.0;
    const auto r = deflect::test::run_process(args, {}, out, after_s);
    if (r.signal == SIGKILL) ++killed;
  }
  const auto final_run = deflect::test::run_process(args, {}, out);
  INFO(final_run.output.substr(final_run.output.size() > 4000 ? final_run.output.size() - 4000 : 0));
  REQUIRE(final_run.exit_code == 0);
  REQUIRE(final_run.output.find("campaign complete") != std::string::npos);

  const auto a = deflect::test::digest(reference_db);
  const auto b = deflect::test::digest(db);
  std::cout << "resume: " << killed << " kill -9 of the campaign process (" << faults.size()
            << " at chosen points, 5 at random times), " << torn << " torn histories; events: adopted "
            << count(final_run.output, "\"event\":\"adopted\"") << ", lost "
            << count(final_run.output, "\"event\":\"lost\"") << "; runs " << b.runs.size() << " (reference "
            << a.runs.size() << "), attempts " << b.total_attempts << " (reference " << a.total_attempts << ")\n";
  // How many kills land depends on timing (a random kill may come after the campaign completed, a
  // chosen point may lie beyond what is left to do); this only checks the test really interrupted it.
  CHECK(killed >= 8);
  require_same(a, b);
}

TEST_CASE("a solver job killed with SIGKILL is restarted from its checkpoint, and failed runs are retried", "[resume]") {
  TempDir dir("resume-solver");
  auto doc = deflect::test::model_campaign_document(DEFLECT_MODEL_SOLVER);
  doc["campaign"]["phases"] = json::array({doc["campaign"]["phases"][0]});
  doc["campaign"]["phases"][0]["scans"] = 1;
  doc["campaign"]["phases"][0]["first_scan_runs"] = 4;
  doc["campaign"]["early_stop"]["enabled"] = false;
  doc["model"]["seconds_per_row"] = 0.001;
  const auto reference_db = new_campaign(dir, "reference", doc);
  RunOptions local;
  local.log_style = LogStyle::quiet;
  local.db_path = reference_db.string();
  REQUIRE(run_campaign(local).complete);

  // Every run's first attempt kills itself at row 23 (its newest checkpoint holds rows 0-19).
  doc["model"]["crash_once_at_row"] = 23;
  const auto crashed_db = new_campaign(dir, "crashed", doc);
  local.db_path = crashed_db.string();
  const auto crashed = run_campaign(local);
  REQUIRE(crashed.complete);
  CHECK(crashed.finished == 4);
  const auto a = deflect::test::digest(reference_db);
  const auto b = deflect::test::digest(crashed_db);
  require_same(a, b);
  CHECK(b.total_attempts == 2 * a.total_attempts);

  // The restarted histories equal the uninterrupted ones, row for row.
  auto ref_store = deflect::db::Store::open(reference_db.string(), {.read_only = true});
  auto crash_store = deflect::db::Store::open(crashed_db.string(), {.read_only = true});
  const auto ref_runs = ref_store.runs(ref_store.only_campaign().id);
  const auto crash_runs = crash_store.runs(crash_store.only_campaign().id);
  double worst = 0.0;
  std::size_t rows = 0;
  for (std::size_t i = 0; i < ref_runs.size(); ++i) {
    const auto h1 = ref_store.history(ref_runs[i].id);
    const auto h2 = crash_store.history(crash_runs[i].id);
    REQUIRE(h1.size() == h2.size());
    REQUIRE(h1.size() == 51);
    for (std::size_t k = 0; k < h1.size(); ++k) {
      worst = std::max({worst, std::abs(h1[k].time_s - h2[k].time_s), std::abs(h1[k].delta_v_m_s - h2[k].delta_v_m_s)});
    }
    rows += h1.size();
    CHECK(fs::exists(fs::path(crash_runs[i].run_dir) / "crashed.marker"));
  }
  std::cout << "resume: 4 solver jobs killed at row 23 and restarted from row 20: " << rows
            << " history rows, largest difference to the uninterrupted runs " << worst << "\n";
  CHECK(worst == 0.0);

  // Runs that fail on every attempt are retried max_attempts times, then stay failed with the reason.
  auto failing = doc;
  failing["model"].erase("crash_once_at_row");
  failing["model"]["fail_when"] = {{"pointer", "/target/material/porosity/porosity"}, {"above", 0.3}};
  const auto failing_db = new_campaign(dir, "failing", failing);
  const auto failed = run_campaign(inprocess_options(failing_db));
  REQUIRE(failed.complete);
  auto store = deflect::db::Store::open(failing_db.string(), {.read_only = true});
  int failed_runs = 0;
  for (const auto& run : store.runs(store.only_campaign().id)) {
    if (run.parameters.at("porosity") > 0.3) {
      ++failed_runs;
      CHECK(run.state == deflect::db::RunState::failed);
      CHECK(run.attempt == 3);
      CHECK(run.reason.find("model failure") != std::string::npos);
    } else {
      CHECK(run.state == deflect::db::RunState::finished);
      CHECK(run.attempt == 1);
    }
  }
  CHECK(failed_runs > 0);
  CHECK(failed.failed == failed_runs);

  // A run spec the solver refuses (exit 2) is not retried.
  auto refused = doc;
  refused["model"].erase("crash_once_at_row");
  refused["model"]["terms"][0]["pointer"] = "/target/no_such_key";
  const auto refused_db = new_campaign(dir, "refused", refused);
  local.db_path = refused_db.string();
  const auto r = run_campaign(local);
  REQUIRE(r.complete);
  CHECK(r.failed == 4);
  auto refused_store = deflect::db::Store::open(refused_db.string(), {.read_only = true});
  for (const auto& run : refused_store.runs(refused_store.only_campaign().id)) {
    CHECK(run.attempt == 1);
    CHECK(run.reason.rfind("config error", 0) == 0);
  }
}
