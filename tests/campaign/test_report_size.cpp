// Where the report page's bytes go (embedded data vs. page and script), before and after the plotted
// series are rounded to 5 significant digits and thinned to at most 200 points per history, for a
// 12-run and an 80-run campaign; and that the rounding and thinning change nothing a figure can show.
#include "campaign_test_support.hpp"

#include "deflect/campaign/translate.hpp"
#include "deflect/campaign/report.hpp"
#include "deflect/db/store.hpp"
#include "deflect/extrapolate/history_fit.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

using namespace deflect;
using deflect::test::TempDir;

namespace {

// n runs over two axes, all finished, each with a history of `rows` samples of
// ΔV(t) = C1 (1 − exp(−t/τ)) + noise and its real fit_history extrapolation.
// In memory: the report reads the same through the Store API, without a file's fsyncs.
db::Store fill(const TempDir& dir, const std::string& name, int n, int rows) {
  auto store = db::Store::open_memory();
  db::CampaignRecord campaign;
  campaign.name = name;
  campaign.axis_names = {"Y_s0_Pa", "porosity"};
  campaign.target_delta_v_m_s = -0.01972;
  campaign.target_tolerance_m_s = 0.0007;
  const auto campaign_id = store.create_campaign(campaign);
  db::PhaseRecord phase;
  phase.campaign_id = campaign_id;
  phase.name = "p";
  const auto phase_id = store.add_phase(phase);
  db::ScanRecord scan;
  scan.campaign_id = campaign_id;
  scan.phase_id = phase_id;
  scan.kind = "random";
  const auto scan_id = store.add_scan(scan);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 1e-5);  // [m/s]
  for (int k = 0; k < n; ++k) {
    db::RunRecord run;
    run.campaign_id = campaign_id;
    run.scan_id = scan_id;
    run.parameters = {{"Y_s0_Pa", std::pow(10.0, 3.0 + 3.0 * u(rng))}, {"porosity", 0.1 + 0.4 * u(rng)}};
    const auto id = store.add_run(run);
    db::JobInfo job;
    job.launcher = "local";
    store.mark_submitted(id, job, (dir / ("run" + std::to_string(k))).string());
    const double c1 = -0.01 - 0.03 * u(rng), tau = 0.2 + 0.3 * u(rng);  // [m/s], [s]
    db::RunOutcome outcome;
    std::vector<double> t, dv;
    for (int i = 0; i < rows; ++i) {
      db::HistorySample s;
      s.time_s = 3.0 * (i + 1) / rows;
      s.delta_v_m_s = c1 * (1.0 - std::exp(-s.time_s / tau)) + noise(rng);
      s.beta = 2.0 + 30.0 * std::abs(s.delta_v_m_s);
      t.push_back(s.time_s);
      dv.push_back(s.delta_v_m_s);
      outcome.history.push_back(s);
    }
    const auto fit = extrapolate::fit_history(t, dv);
    db::MetricsRecord m;
    m.status = "finished";
    m.delta_v_m_s = dv.back();
    m.simulated_time_s = t.back();
    outcome.metrics = m;
    outcome.fits.push_back(campaign::fit_record(fit, "delta_v"));
    store.finish_run(id, outcome);
  }
  return store;
}

struct Size {
  std::size_t page = 0, data = 0;
};

Size measure(const db::Store& store, const campaign::ReportOptions& options) {
  const auto data = campaign::report_data(store, store.only_campaign().id, options);
  return {campaign::report_html(data).size(), data.dump().size()};
}

// The largest difference between the full-precision histories and the drawn ones, relative to each
// run's ΔV range, where a drawn sample stands for the original at the same time.
double worst_drawn_error(const db::Store& store, const campaign::ReportOptions& drawn) {
  const auto id = store.only_campaign().id;
  campaign::ReportOptions full = drawn;
  full.plot_digits = 17;
  full.max_history_points = 1 << 30;
  const auto a = campaign::report_data(store, id, full), b = campaign::report_data(store, id, drawn);
  double worst = 0.0;
  for (std::size_t r = 0; r < a.at("runs").size(); ++r) {
    const auto& ta = a["runs"][r]["history"]["t"];
    const auto& ya = a["runs"][r]["history"]["delta_v"];
    const auto& tb = b["runs"][r]["history"]["t"];
    const auto& yb = b["runs"][r]["history"]["delta_v"];
    double lo = 0.0, hi = 0.0;
    for (const auto& y : ya) lo = std::min(lo, y.get<double>()), hi = std::max(hi, y.get<double>());
    std::size_t j = 0;
    for (std::size_t i = 0; i < tb.size(); ++i) {
      while (j + 1 < ta.size() && std::abs(ta[j].get<double>() - tb[i].get<double>()) >
                                      std::abs(ta[j + 1].get<double>() - tb[i].get<double>()))
        ++j;
      worst = std::max(worst, std::abs(yb[i].get<double>() - ya[j].get<double>()) / (hi - lo));
    }
  }
  return worst;
}

void compare_sizes(int runs, int rows) {
  TempDir dir("report-size");
  campaign::ReportOptions before;  // the page as it was: full precision, every history sample
  before.plot_digits = 17;
  before.max_history_points = 1 << 30;
  const campaign::ReportOptions after;
  const auto store = fill(dir, "c", runs, rows);
  const auto b = measure(store, before), a = measure(store, after);
  const double drawn_error = worst_drawn_error(store, after);
  std::cout << "report size, " << runs << " runs x " << rows << " history rows: before " << b.page / 1024
            << " KiB (data " << b.data / 1024 << " KiB, page and script " << (b.page - b.data) / 1024
            << " KiB); after " << a.page / 1024 << " KiB (data " << a.data / 1024 << " KiB); drawn dV differs by "
            << drawn_error << " of each run's range at most\n";
  CHECK(a.page < b.page);
  CHECK(a.page - a.data == b.page - b.data);  // the script is unchanged; only the data shrank
  // Every drawn sample is an original sample rounded to 5 digits: none moves by 1/1000 of its
  // panel's height (under one pixel). Thinning keeps 200 evenly spread samples of a smooth curve.
  CHECK(drawn_error < 1e-3);
}

}  // namespace

TEST_CASE("report size: where the bytes go, before and after rounding and thinning", "[report][size]") {
  compare_sizes(12, 60);
  compare_sizes(80, 60);
}

// Long histories (a real solver's cadence) are where thinning pays; the fits of 80 x 1000 rows take
// about half a minute on 2 cores, so this one is not in the default suite.
TEST_CASE("report size: 80 runs with 1000-row histories", "[.][slow][report][size]") { compare_sizes(80, 1000); }
