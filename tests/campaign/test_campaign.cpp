// A whole campaign over the model solver (TEST DOUBLE of `deflect solve`): scans, surrogate hit
// rates, early stops and the time they save, the extrapolated ΔV∞ against the model's exact value,
// and the command line (`campaign new|run`, `extrapolate`).
#include "campaign_test_support.hpp"
#include "model_solver.hpp"

#include "deflect/campaign/campaign.hpp"
#include "deflect/campaign/config.hpp"
#include "deflect/campaign/query.hpp"
#include "deflect/campaign/report.hpp"
#include "deflect/campaign/status.hpp"
#include "deflect/db/store.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <map>

using namespace deflect::campaign;
using deflect::test::TempDir;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

int model_solve(const JobRequest& r, const std::function<bool()>& should_stop) {
  return deflect::test::run_model_solver({(r.run_dir / "run.json").string(), r.run_dir.string(), r.restart}, should_stop);
}

std::vector<std::string> deflect_args(std::vector<std::string> tail) {
  tail.insert(tail.begin(), DEFLECT_BINARY);
  return tail;
}

}  // namespace

TEST_CASE("an in-process campaign finds runs in the target window and stops hopeless ones early", "[campaign]") {
  TempDir dir("campaign");
  auto doc = deflect::test::model_campaign_document(DEFLECT_MODEL_SOLVER);
  // 6 ms of wall time per history row of 0.02 s simulated (0.3 s per 1-s run): slow enough that a
  // monitor pass (fits of every running history, ~10-30 ms on a slow core) lands its verdict within
  // a few rows; at 2 ms per row the stop times measured the machine's speed, not the rule. A build
  // that runs the monitor slower (the sanitizers: DEFLECT_TEST_TIME_SCALE) paces the rows slower by
  // as much; at 6 ms under ASan every run ended before its stop arrived (saved 0 s).
  doc["model"]["seconds_per_row"] = 0.006 * deflect::test::test_time_scale();
  deflect::test::write_json(dir / "campaign.json", doc);
  const auto db = dir / "c.sqlite";
  create_campaign((dir / "campaign.json").string(), db.string());
  CHECK_THROWS_WITH(create_campaign((dir / "campaign.json").string(), db.string()), Catch::Contains("already holds"));

  std::ostringstream log;
  RunOptions options;
  options.db_path = db.string();
  options.log_style = LogStyle::structured;
  options.log = &log;
  options.make_launcher = [](const CampaignConfig&) { return make_inprocess_launcher(1, model_solve); };
  const auto summary = run_campaign(options);
  print_summary(std::cout, summary);
  REQUIRE(summary.complete);
  CHECK(summary.scans == 5);
  CHECK(summary.active == 0);
  CHECK(summary.failed == 0);
  CHECK(summary.runs == summary.finished + summary.stopped_early);
  CHECK(summary.stopped_early > 0);
  // Where a run actually stops depends on when the monitor's signal arrives (wall time, load), so
  // the bound is on what the rule decided, a function of the stored history rows only: verdicts by
  // t = 0.5 s of 1 s on average (read back from the stored reasons, below). The actual saving is > 0.
  CHECK(summary.simulated_time_saved_s > 0.0);
  CHECK(summary.successes > 0);
  CHECK(log.str().find("\"event\":\"scan_planned\"") != std::string::npos);

  const auto config = load_campaign_config((dir / "campaign.json").string());
  auto store = deflect::db::Store::open(db.string(), {.read_only = true});
  const auto campaign = store.only_campaign();
  double decided_saving_s = 0.0;  // sum over stopped runs of (t_end - the verdict's prefix time)
  for (const auto& run : store.runs(campaign.id)) {
    if (run.state != deflect::db::RunState::stopped_early) continue;
    const std::string tag = "early stop at t = ";
    const auto at = run.reason.find(tag);
    REQUIRE(at != std::string::npos);
    const double t_end = deflect::test::read_json(fs::path(run.run_dir) / "run.json").at("controls").at("t_end_s").get<double>();
    decided_saving_s += t_end - std::stod(run.reason.substr(at + tag.size()));
  }
  std::cout << "early stop: verdicts saved " << decided_saving_s << " s of simulated time over " << summary.stopped_early
            << " runs (the runs' actual stops: " << summary.simulated_time_saved_s << " s)\n";
  CHECK(decided_saving_s > 0.5 * summary.stopped_early);

  // One success rule (outcome.hpp): the scan loop's summary and events, query, status and report agree.
  std::size_t success_events = 0;
  for (std::size_t at = 0; (at = log.str().find("\"verdict\":\"success\"", at)) != std::string::npos; ++at) ++success_events;
  QueryOptions successful;
  successful.successful_only = true;
  const auto queried = run_query(store, successful).rows.size();
  const auto status = campaign_status(store);
  const auto report = report_data(store, campaign.id);
  std::cout << "successes: summary " << summary.successes << ", events " << success_events << ", query " << queried
            << ", status " << status.totals.successes << ", report " << report.at("successful_count") << "\n";
  CHECK(success_events == static_cast<std::size_t>(summary.successes));
  CHECK(queried == static_cast<std::size_t>(summary.successes));
  CHECK(status.totals.successes == summary.successes);
  CHECK(report.at("successful_count") == summary.successes);
  std::map<std::int64_t, int> scan_of;
  for (const auto& scan : store.scans(campaign.id)) scan_of[scan.id] = scan.index;
  std::map<int, std::pair<int, int>> hits_per_scan;  // scan → (runs whose true ΔV∞ is in the window, runs)
  double worst_finished = 0.0, worst_stopped_sigma = 0.0;
  for (const auto& run : store.runs(campaign.id)) {
    std::vector<double> p;
    for (const auto& axis : config.axis_names) p.push_back(run.parameters.at(axis));
    const auto spec = deflect::test::read_json(fs::path(run.run_dir) / "run.json");
    CHECK(spec.at(json::json_pointer("/target/material/damage/P_min_Pa")).get<double>() == -run.parameters.at("neg_P_min_Pa"));
    const double truth = deflect::test::model_delta_v_inf(spec);
    auto& [hits, total] = hits_per_scan[scan_of[run.scan_id]];
    hits += config.in_window(truth) ? 1 : 0;
    ++total;
    const auto metrics = store.metrics(run.id);
    REQUIRE(metrics);
    REQUIRE(metrics->delta_v_inf_m_s);
    if (run.state == deflect::db::RunState::finished) {
      worst_finished = std::max(worst_finished, std::abs(*metrics->delta_v_inf_m_s - truth));
    } else {
      REQUIRE(run.state == deflect::db::RunState::stopped_early);
      CHECK(run.reason.find("early stop") != std::string::npos);
      CHECK_FALSE(config.in_window(truth));  // never stops a run that would have hit
      worst_stopped_sigma = std::max(worst_stopped_sigma,
                                     std::abs(*metrics->delta_v_inf_m_s - truth) / *metrics->delta_v_inf_stderr_m_s);
    }
  }
  std::cout << "campaign: true hits per scan (runs in the window / runs):";
  for (const auto& [scan, counts] : hits_per_scan) std::cout << " " << scan << ":" << counts.first << "/" << counts.second;
  std::cout << "\ncampaign: largest |dV_inf - truth| of finished runs " << worst_finished
            << " m/s; of runs stopped early " << worst_stopped_sigma << " sigma\n";
  CHECK(worst_finished < 1e-4);      // noise 2e-5 m/s, window half-width 1e-3 m/s
  CHECK(worst_stopped_sigma < 5.0);
  const auto& [random_hits, random_total] = hits_per_scan[0];
  int surrogate_hits = 0, surrogate_total = 0;
  for (const auto& [scan, counts] : hits_per_scan) {
    if (scan == 0) continue;
    surrogate_hits += counts.first;
    surrogate_total += counts.second;
  }
  const double random_rate = static_cast<double>(random_hits) / random_total;
  const double surrogate_rate = static_cast<double>(surrogate_hits) / surrogate_total;
  INFO("random " << random_rate << ", surrogate " << surrogate_rate);
  CHECK(surrogate_rate > random_rate);
  CHECK(surrogate_rate >= 0.3);
}

TEST_CASE("the command line: campaign new, campaign run, extrapolate", "[campaign]") {
  TempDir dir("campaign-cli");
  auto doc = deflect::test::model_campaign_document(DEFLECT_MODEL_SOLVER);
  doc["campaign"]["phases"] = json::array({doc["campaign"]["phases"][0]});
  doc["campaign"]["phases"][0]["scans"] = 2;
  doc["campaign"]["phases"][0]["first_scan_runs"] = 6;
  deflect::test::write_json(dir / "good.json", doc);
  auto bad = doc;
  bad["campaign"]["target"]["tolerance_m_s"] = 0;
  deflect::test::write_json(dir / "bad.json", bad);
  const auto db = (dir / "x.sqlite").string();

  const auto refused = deflect::test::run_process(deflect_args({"campaign", "new", (dir / "bad.json").string(), "--db", db}),
                                                  {}, dir / "bad.log");
  INFO(refused.output);
  CHECK(refused.exit_code == 2);
  CHECK(refused.output.find("/campaign/target/tolerance_m_s") != std::string::npos);
  CHECK_FALSE(fs::exists(db));

  const auto created = deflect::test::run_process(deflect_args({"campaign", "new", (dir / "good.json").string(), "--db", db}),
                                                  {}, dir / "new.log");
  INFO(created.output);
  CHECK(created.exit_code == 0);
  CHECK(created.output.find("created campaign 'model-test'") != std::string::npos);

  const auto ran = deflect::test::run_process(deflect_args({"campaign", "run", "--db", db, "--cores", "2", "--log", "json"}),
                                              {}, dir / "run.log");
  INFO(ran.output);
  CHECK(ran.exit_code == 0);
  CHECK(ran.output.find("campaign complete: 2 scans") != std::string::npos);
  CHECK(ran.output.find("\"event\":\"submitted\"") != std::string::npos);
  // Running a complete campaign again does nothing and says so.
  const auto again = deflect::test::run_process(deflect_args({"campaign", "run", "--db", db}), {}, dir / "again.log");
  CHECK(again.exit_code == 0);
  CHECK(again.output.find("\"event\":\"submitted\"") == std::string::npos);

  // extrapolate on a finished run folder: the fit's ΔV∞ against the model's exact value.
  auto store = deflect::db::Store::open(db, {.read_only = true});
  std::optional<deflect::db::RunRecord> finished;
  for (const auto& run : store.runs(store.only_campaign().id)) {
    if (run.state == deflect::db::RunState::finished) finished = run;
  }
  REQUIRE(finished);
  const auto fitted = deflect::test::run_process(deflect_args({"extrapolate", finished->run_dir, "--json"}), {}, dir / "ex.log");
  INFO(fitted.output);
  REQUIRE(fitted.exit_code == 0);
  const auto fit = json::parse(fitted.output.substr(fitted.output.find("{\"")));
  const double truth = deflect::test::model_delta_v_inf(deflect::test::read_json(fs::path(finished->run_dir) / "run.json"));
  const double value = fit.at("dv_inf").get<double>();
  std::cout << "campaign: deflect extrapolate " << value << " m/s vs exact " << truth << " m/s, error "
            << std::abs(value - truth) << " m/s\n";
  CHECK(std::abs(value - truth) < 1e-4);
  const auto text = deflect::test::run_process(deflect_args({"extrapolate", finished->run_dir}), {}, dir / "ex2.log");
  CHECK(text.output.find("delta_v(inf) = ") != std::string::npos);
}
