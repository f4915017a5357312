// `deflect campaign rerun`: re-runs linked to their originals, overrides reaching run.json, no early
// stop for re-runs, the ΔV shift the model predicts, resume, bad input, and the command line.
// The solver is the model solver (TEST DOUBLE, tests/campaign/model_solver): its ΔV∞ gets one more
// term here, 0.1 m/s · log10(ρ0 / 2680 kg/m³) with ρ0 read from /target/material/eos/rho0_kg_m3, so
// an EOS override that changes ρ0 shifts ΔV∞ by a known amount.
#include "campaign_test_support.hpp"
#include "model_solver.hpp"

#include "deflect/campaign/campaign.hpp"
#include "deflect/campaign/rerun.hpp"
#include "deflect/db/store.hpp"
#include "deflect/solver/config.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>

using namespace deflect::campaign;
using deflect::test::TempDir;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

constexpr double rho0_search_kg_m3 = 2680.0;  // granite's Tillotson ρ0, the search's EOS
constexpr double rho0_rerun_kg_m3 = 2630.0;   // granite's Mie-Grüneisen ρ0, the re-run's EOS
constexpr double rho_weight_m_s = 0.1;        // [m/s] per decade of ρ0 in the model's ΔV∞
const std::string eos_override =
    R"(/target/material/eos={"type": "mie_gruneisen", "material": "granite", "rho0_kg_m3": 2630})";

double expected_shift_m_s() { return rho_weight_m_s * std::log10(rho0_rerun_kg_m3 / rho0_search_kg_m3); }

// One phase of two scans over the model, a full solver material in the template (so the solver's
// material reader checks the overridden EOS), early stop as in the other campaign tests.
json rerun_document(const std::string& model_solver, double seconds_per_row) {
  auto doc = deflect::test::model_campaign_document(model_solver);
  doc["target"]["material"] = {
      {"name", "asteroid"},
      {"eos", {{"type", "tillotson"}, {"material", "granite"}, {"rho0_kg_m3", rho0_search_kg_m3}}},
      {"strength",
       {{"model", "collins"}, {"Y_s0_Pa", 1e4}, {"Y_d0_Pa", 1e2}, {"G_s0_Pa", 1e10}, {"G_d0_Pa", 1e8},
        {"Y_M_Pa", 3.5e9}, {"mu_intact", 1.2}, {"mu_damaged", 0.6}}},
      {"damage",
       {{"model", "weibull"}, {"k_per_m3", 5e30}, {"m", 9}, {"P_min_Pa", -1e3}, {"P_d_min_Pa", -100.0},
        {"activation", "pseudo_plastic_strain"}, {"crack_speed_fraction", 0.4}}},
      {"porosity", {{"model", "strain_alpha"}, {"porosity", 0.2}, {"eps_e", -0.000188}, {"kappa", 0.9}}}};
  doc["model"]["terms"].push_back({{"pointer", "/target/material/eos/rho0_kg_m3"},
                                   {"weight_m_s", rho_weight_m_s},
                                   {"log10", true},
                                   {"reference", rho0_search_kg_m3}});
  doc["model"]["seconds_per_row"] = seconds_per_row;
  doc["campaign"]["phases"] = json::array({doc["campaign"]["phases"][0]});
  doc["campaign"]["phases"][0]["scans"] = 2;
  doc["campaign"]["phases"][0]["first_scan_runs"] = 8;
  // 11 runs are too few to teach the calibrated forecast; the model solver's histories are exact
  // exponentials, whose prefix fits the sigma rule may trust, and the test needs stopped originals.
  doc["campaign"]["early_stop"]["sigma_fallback"] = true;
  return doc;
}

int model_solve(const JobRequest& r, const std::function<bool()>& should_stop) {
  return deflect::test::run_model_solver({(r.run_dir / "run.json").string(), r.run_dir.string(), r.restart}, should_stop);
}

RunOptions inprocess_options(const fs::path& db) {
  RunOptions options;
  options.db_path = db.string();
  options.log_style = LogStyle::quiet;
  options.make_launcher = [](const CampaignConfig&) { return make_inprocess_launcher(1, model_solve); };
  return options;
}

fs::path new_campaign(const TempDir& dir, const std::string& name, const json& doc) {
  fs::create_directories(dir / name);
  const fs::path config = dir / name / "campaign.json";
  deflect::test::write_json(config, doc);
  const fs::path db = dir / name / "campaign.sqlite";
  create_campaign(config.string(), db.string());
  return db;
}

RerunRequest eos_request(const fs::path& db, std::vector<std::int64_t> runs = {}) {
  RerunRequest request;
  request.db_path = db.string();
  request.run_ids = std::move(runs);
  QueryOptions ended;
  ended.states = {deflect::db::RunState::finished, deflect::db::RunState::stopped_early};
  request.selection = ended;
  request.overrides = {eos_override};
  request.phase_name = "eos_mg";
  return request;
}

struct Line {
  std::int64_t original = 0;
  std::string state;
  std::string parameters;
  std::optional<double> dv_inf;
  int attempts = 0;
};

// The re-runs of a database by original, with what must agree between two ways of getting there.
std::map<std::int64_t, Line> rerun_lines(const fs::path& db) {
  auto store = deflect::db::Store::open(db.string(), {.read_only = true});
  std::map<std::int64_t, Line> out;
  for (const auto& run : store.runs(store.only_campaign().id)) {
    if (!run.rerun_of) continue;
    Line l;
    l.original = *run.rerun_of;
    l.state = deflect::db::to_string(run.state);
    for (const auto& [k, v] : run.parameters) l.parameters += k + "=" + deflect::test::exact(v) + " ";
    if (const auto m = store.metrics(run.id)) l.dv_inf = m->delta_v_inf_m_s;
    l.attempts = run.attempt;
    out[l.original] = l;
  }
  return out;
}

// The search's scans and runs (what the surrogate planned), without ids: re-runs planned earlier
// or later take other ids.
std::vector<std::string> search_lines(const fs::path& db) {
  auto store = deflect::db::Store::open(db.string(), {.read_only = true});
  const auto campaign = store.only_campaign();
  std::vector<std::string> out;
  std::map<std::int64_t, int> scan_index;
  for (const auto& scan : store.scans(campaign.id)) {
    scan_index[scan.id] = scan.index;
    if (scan.kind != "rerun")
      out.push_back("scan " + std::to_string(scan.index) + " seed " + std::to_string(scan.seed) + " " + scan.kind +
                    " candidates " + std::to_string(scan.candidate_count));
  }
  for (const auto& run : store.runs(campaign.id)) {
    if (run.rerun_of) continue;
    std::string line = "scan " + std::to_string(scan_index[run.scan_id]) + " " + deflect::db::to_string(run.state);
    for (const auto& [k, v] : run.parameters) line += " " + k + "=" + deflect::test::exact(v);
    if (const auto m = store.metrics(run.id); m && m->delta_v_inf_m_s) line += " dv_inf=" + deflect::test::exact(*m->delta_v_inf_m_s);
    out.push_back(line);
  }
  return out;
}

std::size_t phase_count(const fs::path& db) {
  auto store = deflect::db::Store::open(db.string(), {.read_only = true});
  return store.phases(store.only_campaign().id).size();
}

std::vector<std::string> deflect_args(std::vector<std::string> tail) {
  tail.insert(tail.begin(), DEFLECT_BINARY);
  return tail;
}

}  // namespace

TEST_CASE("rerun: linked re-runs get the overridden EOS, run to the end, and shift dV as the model says", "[rerun]") {
  TempDir dir("rerun-eos");
  const auto db = new_campaign(dir, "c", rerun_document(DEFLECT_MODEL_SOLVER, 0.0005));
  const auto search = run_campaign(inprocess_options(db));
  REQUIRE(search.complete);
  const auto plan = plan_rerun(eos_request(db));
  std::cout << "rerun: search " << search.runs << " runs (" << search.stopped_early << " stopped early); re-running "
            << plan.originals.size() << " ended runs as phase '" << plan.phase_name << "'\n";
  REQUIRE(plan.originals.size() == static_cast<std::size_t>(search.finished + search.stopped_early));
  const auto done = run_campaign(inprocess_options(db));
  REQUIRE(done.complete);
  CHECK(done.reruns == static_cast<int>(plan.originals.size()));
  CHECK(done.successes == search.successes);  // re-runs never count as the search's successes

  auto store = deflect::db::Store::open(db.string(), {.read_only = true});
  const auto campaign = store.only_campaign();
  int stopped_originals = 0;
  double worst_vs_model = 0.0;  // [m/s] largest |re-run ΔV∞ − the model's ΔV∞ for its run.json|
  for (std::size_t i = 0; i < plan.reruns.size(); ++i) {
    const auto rerun = store.run(plan.reruns[i]);
    const auto original = store.run(plan.originals[i]);
    REQUIRE(rerun.rerun_of == original.id);
    CHECK(rerun.parameters == original.parameters);
    // Re-runs are a comparison: none is stopped early, though most lie outside the target window.
    CHECK(rerun.state == deflect::db::RunState::finished);
    if (original.state == deflect::db::RunState::stopped_early) ++stopped_originals;
    const auto spec = deflect::test::read_json(fs::path(rerun.run_dir) / "run.json");
    CHECK(spec.at("/target/material/eos/type"_json_pointer) == "mie_gruneisen");
    CHECK(spec.at("/_deflect_campaign/rerun_of"_json_pointer) == original.id);
    const auto original_spec = deflect::test::read_json(fs::path(original.run_dir) / "run.json");
    CHECK(original_spec.at("/target/material/eos/type"_json_pointer) == "tillotson");
    // The bindings still write the run's parameters over the overridden template.
    CHECK(spec.at("/target/material/porosity/porosity"_json_pointer) == original.parameters.at("porosity"));
    const double truth = deflect::test::model_delta_v_inf(spec);
    const double got = *store.metrics(rerun.id)->delta_v_inf_m_s;
    INFO("run " << rerun.id << ": dV_inf " << got << " vs the model's " << truth);
    CHECK(std::abs(got - truth) < 1e-4);
    worst_vs_model = std::max(worst_vs_model, std::abs(got - truth));
  }
  std::cout << "rerun: largest |re-run dV_inf - model dV_inf| = " << worst_vs_model << " m/s over "
            << plan.reruns.size() << " re-runs (bound 1e-4; the model's noise amplitude is 2e-5)\n";
  CHECK(stopped_originals > 0);

  const auto comparison = compare_rerun(store, "", "eos_mg");
  REQUIRE(comparison.compared == plan.reruns.size());
  REQUIRE(comparison.mean_shift_m_s);
  REQUIRE(comparison.sd_shift_m_s);
  const double error = std::abs(*comparison.mean_shift_m_s - expected_shift_m_s());
  std::cout << "rerun: mean shift " << *comparison.mean_shift_m_s << " +- " << *comparison.sd_shift_m_s
            << " m/s (sd) over " << comparison.compared << " pairs; the model's shift " << expected_shift_m_s()
            << " m/s; error of the mean " << error << " m/s; " << stopped_originals
            << " originals had been stopped early; in window: " << comparison.originals_in_window << " originals, "
            << comparison.reruns_in_window << " re-runs\n";
  CHECK(error < 1e-4);
  CHECK(*comparison.sd_shift_m_s < 1e-4);
  std::ostringstream table;
  write_rerun_comparison(table, comparison, OutputFormat::table);
  std::cout << table.str();
  CHECK(table.str().find("mean") != std::string::npos);

  // deflect query: the search by default, the re-run phase when asked, with the overridden ρ0.
  CHECK(run_query(store, {}).rows.size() == static_cast<std::size_t>(search.finished));
  QueryOptions phase;
  phase.phases = {"eos_mg"};
  const auto reruns = run_query(store, phase);
  REQUIRE(reruns.rows.size() == plan.reruns.size());
  for (const auto& row : reruns.rows) {
    REQUIRE(row.bulk_density_kg_m3);
    CHECK(*row.bulk_density_kg_m3 == Approx(rho0_rerun_kg_m3 * (1.0 - row.run.parameters.at("porosity"))));
  }
  phase.phases = {"no-such-phase"};
  CHECK_THROWS_AS(run_query(store, phase), std::invalid_argument);
  (void)campaign;
}

TEST_CASE("rerun: planned mid-search and interrupted again and again, it ends as an uninterrupted one", "[rerun][resume]") {
  TempDir dir("rerun-resume");
  auto doc = rerun_document(DEFLECT_MODEL_SOLVER, 0.001);
  // Each interruption stops the in-process job at a checkpoint and its continuation counts as an
  // attempt; so many interruptions would exhaust the default 3 attempts of an unlucky run.
  doc["campaign"]["max_attempts"] = 50;

  // Uninterrupted: the whole search, then the re-run of the runs the first scan ended with.
  const auto reference = new_campaign(dir, "reference", doc);
  REQUIRE(run_campaign(inprocess_options(reference)).complete);
  std::vector<std::int64_t> first_scan_runs;
  {
    auto store = deflect::db::Store::open(reference.string(), {.read_only = true});
    const auto c = store.only_campaign();
    for (const auto& run : store.runs_of_scan(store.scans(c.id).front().id)) first_scan_runs.push_back(run.id);
  }
  REQUIRE(plan_rerun(eos_request(reference, first_scan_runs)).reruns.size() == first_scan_runs.size());
  REQUIRE(run_campaign(inprocess_options(reference)).complete);

  // Interrupted: stopped every few passes; the re-run is planned as soon as the first scan ended,
  // while the search goes on, and both are interrupted until complete.
  const auto interrupted = new_campaign(dir, "interrupted", doc);
  std::mt19937 rng(3);
  int starts = 0;
  bool planned = false;
  CampaignSummary last;
  while (starts < 200) {
    auto options = inprocess_options(interrupted);
    options.max_passes = 6 + static_cast<long>(rng() % 12);
    last = run_campaign(options);
    ++starts;
    if (!planned) {
      std::vector<std::int64_t> ids;
      bool first_scan_ended = false;
      {
        auto store = deflect::db::Store::open(interrupted.string(), {.read_only = true});
        const auto c = store.only_campaign();
        const auto first = store.runs_of_scan(store.scans(c.id).front().id);
        first_scan_ended = std::all_of(first.begin(), first.end(), [](const deflect::db::RunRecord& r) {
          return deflect::db::is_final(r.state);
        });
        for (const auto& r : first) ids.push_back(r.id);
      }
      if (first_scan_ended) {
        REQUIRE(ids == first_scan_runs);
        (void)plan_rerun(eos_request(interrupted, ids));
        planned = true;
        continue;  // `last` predates the re-run phase: on a fast machine the search may be complete already
      }
    }
    if (planned && last.complete) break;
  }
  REQUIRE(planned);
  REQUIRE(last.complete);
  const auto a = rerun_lines(reference);
  const auto b = rerun_lines(interrupted);
  int attempts_a = 0, attempts_b = 0;
  for (const auto& [k, l] : a) attempts_a += l.attempts;
  for (const auto& [k, l] : b) attempts_b += l.attempts;
  std::cout << "rerun resume: " << starts << " starts; re-runs " << b.size() << " (reference " << a.size()
            << "), attempts " << attempts_b << " (reference " << attempts_a << ")\n";
  REQUIRE(a.size() == b.size());
  for (const auto& [original, line] : a) {
    REQUIRE(b.count(original));
    CHECK(b.at(original).state == line.state);
    CHECK(b.at(original).parameters == line.parameters);
    REQUIRE(line.dv_inf);
    REQUIRE(b.at(original).dv_inf);
    CHECK(*b.at(original).dv_inf == *line.dv_inf);  // bit for bit: the same history, row for row
  }
  // The search plans the same scans and runs whether re-runs run beside it or not.
  const auto sa = search_lines(reference);
  const auto sb = search_lines(interrupted);
  REQUIRE(sa.size() == sb.size());
  for (std::size_t i = 0; i < sa.size(); ++i) CHECK(sa[i] == sb[i]);
  CHECK(starts > 3);
}

TEST_CASE("rerun: bad input is refused with what and why, before anything is written", "[rerun]") {
  TempDir dir("rerun-bad");
  auto doc = rerun_document(DEFLECT_MODEL_SOLVER, 0.0);
  doc["campaign"]["phases"][0]["scans"] = 1;
  doc["campaign"]["phases"][0]["first_scan_runs"] = 4;
  const auto db = new_campaign(dir, "c", doc);
  REQUIRE(run_campaign(inprocess_options(db)).complete);
  const auto phases_before = phase_count(db);
  std::size_t phases_expected = phases_before;

  const auto refused = [&](RerunRequest request, const std::string& expected) {
    try {
      (void)plan_rerun(request);
      FAIL("accepted: " << (request.overrides.empty() ? std::string("(no --set)") : request.overrides.front()));
    } catch (const std::exception& e) {
      std::cout << "refused: " << e.what() << "\n";
      CHECK(std::string(e.what()).find(expected) != std::string::npos);
    }
    CHECK(phase_count(db) == phases_expected);  // nothing written
  };
  auto request = eos_request(db, {1, 99});
  refused(request, "has no run 99");
  request = eos_request(db, {1});
  request.overrides = {"/target/material/eoss={\"type\": \"linear\"}"};
  refused(request, "no value at this pointer");
  request.overrides = {"/target/material/eos/material=granite"};
  refused(request, "is not JSON");
  request.overrides = {"/target/material/eos/material"};
  refused(request, "expected POINTER=JSON");
  request.overrides = {"target/material/eos={}"};
  refused(request, "is not a JSON pointer");
  request.overrides = {"/target/material/strength/Y_s0_Pa=5e5"};
  refused(request, "axis 'Y_s0_Pa'");
  request.overrides = {};
  refused(request, "at least one");
  // The overridden spec goes through the checks a config gets: the solver's material reader
  // (file, pointer, allowed values) and the campaign config's own (bindings, t_end).
  request.overrides = {R"(/target/material/eos={"type": "mie_gruneisen", "material": "granit"})"};
  try {
    (void)plan_rerun(request);
    FAIL("an unknown EOS material was accepted");
  } catch (const deflect::solver::ConfigError& e) {
    std::cout << "refused: " << e.what() << "\n";
    CHECK(std::string(e.what()).find("/target/material/eos/material") != std::string::npos);
    CHECK(std::string(e.what()).find("campaign.json") != std::string::npos);
  }
  request.overrides = {R"(/target/material/strength={"model": "collins"})"};
  CHECK_THROWS_AS(plan_rerun(request), deflect::solver::ConfigError);  // Y_s0_Pa's binding has nowhere to go
  request.overrides = {"/controls/t_end_s=\"long\""};
  CHECK_THROWS_AS(plan_rerun(request), deflect::solver::ConfigError);
  request = eos_request(db, {1});
  request.phase_name = "wide";
  refused(request, "is a search phase");
  request = eos_request(db);
  request.selection->successful_only = true;
  request.selection->ranges = {{"porosity", {2.0, 3.0}}};
  refused(request, "no runs selected");
  CHECK(phase_count(db) == phases_before);

  // The same request twice plans once; an overlapping one with the same overrides is refused.
  const auto first = plan_rerun(eos_request(db, {1, 2}));
  CHECK_FALSE(first.already_planned);
  phases_expected = phases_before + 1;
  const auto again = plan_rerun(eos_request(db, {2, 1}));
  CHECK(again.already_planned);
  CHECK(again.reruns == first.reruns);
  auto overlapping = eos_request(db, {2, 3});
  overlapping.phase_name = "eos_mg_2";
  refused(overlapping, "already re-run with these overrides");
  auto renamed = eos_request(db, {1, 3});
  refused(renamed, "with other runs or overrides");
  auto rerun_of_rerun = eos_request(db, {first.reruns[0]});
  rerun_of_rerun.phase_name = "again";
  refused(rerun_of_rerun, "is itself a re-run");
  CHECK(phase_count(db) == phases_before + 1);
}

TEST_CASE("rerun: the command line, killed while planning and while running, and the comparison", "[rerun][cli]") {
  TempDir dir("rerun-cli");
  auto doc = rerun_document(DEFLECT_MODEL_SOLVER, 0.003);
  doc["campaign"]["phases"][0]["scans"] = 1;
  doc["campaign"]["phases"][0]["first_scan_runs"] = 6;
  const auto db = new_campaign(dir, "c", doc);
  const auto log = dir / "out.log";
  const auto search = deflect::test::run_process(deflect_args({"campaign", "run", "--db", db.string(), "--log", "quiet"}), {}, log);
  INFO(search.output);
  REQUIRE(search.exit_code == 0);

  const auto rerun_args = deflect_args({"campaign", "rerun", "--db", db.string(), "--state", "finished", "stopped_early",
                                        "--set", eos_override, "--phase-name", "eos_mg"});
  // Killed inside the planning transaction: nothing is left behind, and the command can be repeated.
  const auto killed = deflect::test::run_process(rerun_args, {"DEFLECT_CAMPAIGN_FAULT=rerun:1"}, dir / "killed.log");
  CHECK(killed.signal == SIGKILL);
  CHECK(phase_count(db) == 1);
  const auto planned = deflect::test::run_process(rerun_args, {}, dir / "planned.log");
  INFO(planned.output);
  REQUIRE(planned.exit_code == 0);
  std::cout << planned.output;
  CHECK(planned.output.find("planned re-run phase 'eos_mg': 6 run(s)") != std::string::npos);
  const auto repeated = deflect::test::run_process(rerun_args, {}, dir / "repeated.log");
  CHECK(repeated.exit_code == 0);
  CHECK(repeated.output.find("was planned already") != std::string::npos);
  CHECK(phase_count(db) == 2);
  const auto bad = deflect::test::run_process(
      deflect_args({"campaign", "rerun", "--db", db.string(), "--runs", "1,77", "--set", eos_override}), {}, dir / "bad.log");
  CHECK(bad.exit_code == 2);
  CHECK(bad.output.find("has no run 77") != std::string::npos);

  // Executing: the campaign process killed after recording its second submission, then resumed;
  // the local launcher's jobs are adopted, so no re-run starts twice.
  const auto run_args = deflect_args({"campaign", "run", "--db", db.string(), "--log", "json"});
  const auto interrupted = deflect::test::run_process(run_args, {"DEFLECT_CAMPAIGN_FAULT=submitted:2"}, dir / "run1.log");
  CHECK(interrupted.signal == SIGKILL);
  const auto resumed = deflect::test::run_process(run_args, {}, dir / "run2.log");
  INFO(resumed.output);
  REQUIRE(resumed.exit_code == 0);
  CHECK(resumed.output.find("campaign complete") != std::string::npos);
  {
    auto store = deflect::db::Store::open(db.string(), {.read_only = true});
    int reruns = 0;
    for (const auto& run : store.runs(store.only_campaign().id)) {
      if (!run.rerun_of) continue;
      ++reruns;
      CHECK(run.state == deflect::db::RunState::finished);
      CHECK(run.attempt == 1);  // nothing ran twice
    }
    CHECK(reruns == 6);
  }

  const auto report = deflect::test::run_process(
      deflect_args({"campaign", "rerun-report", "--db", db.string(), "--phase", "eos_mg", "--format", "json"}), {},
      dir / "report.json");
  REQUIRE(report.exit_code == 0);
  const auto doc_out = json::parse(report.output);
  CHECK(doc_out.at("pairs").size() == 6);
  CHECK(doc_out.at("summary").at("compared") == 6);
  const double mean = doc_out.at("summary").at("mean_shift_m_s").get<double>();
  std::cout << "rerun-report --format json: mean shift " << mean << " m/s (model " << expected_shift_m_s() << ")\n";
  CHECK(std::abs(mean - expected_shift_m_s()) < 1e-4);
  const auto csv = deflect::test::run_process(
      deflect_args({"campaign", "rerun-report", "--db", db.string(), "--phase", "eos_mg", "--format", "csv"}), {},
      dir / "report.csv");
  REQUIRE(csv.exit_code == 0);
  CHECK(std::count(csv.output.begin(), csv.output.end(), '\n') == 7);  // header + 6 pairs
  const auto table = deflect::test::run_process(
      deflect_args({"campaign", "rerun-report", "--db", db.string(), "--phase", "eos_mg"}), {}, dir / "report.txt");
  std::cout << table.output;
  CHECK(table.output.find("shift (re-run dV - original dV): mean") != std::string::npos);
  const auto no_phase = deflect::test::run_process(
      deflect_args({"campaign", "rerun-report", "--db", db.string(), "--phase", "wide"}), {}, dir / "nophase.txt");
  CHECK(no_phase.exit_code == 2);
  const auto query = deflect::test::run_process(
      deflect_args({"query", "--db", db.string(), "--phase", "eos_mg", "--format", "json"}), {}, dir / "query.json");
  REQUIRE(query.exit_code == 0);
  CHECK(json::parse(query.output).at("count") == 6);
}
