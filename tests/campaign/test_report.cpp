// `deflect report`: the data it draws is the database's, fits are the extrapolation library's, and the
// page opens in headless Chromium with every plot drawn and no script error.
#include "deflect/campaign/translate.hpp"
#include "deflect/campaign/launch_slurm.hpp"  // detail::run_command
#include "deflect/campaign/report.hpp"
#include "deflect/campaign/slice.hpp"
#include "deflect/extrapolate/history_fit.hpp"
#include "slice_test_support.hpp"

#include <catch2/catch.hpp>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <regex>

using namespace deflect;
namespace fs = std::filesystem;

namespace {

const std::vector<std::string> paper_axes = {"Y_s0_Pa", "Y_d0_Pa", "G_s0_Pa", "G_d0_Pa", "neg_P_min_Pa", "neg_Pd_min_Pa",
                                             "porosity"};
constexpr double target_m_s = -0.01972;     // the paper's inverse test: −1.972 ± 0.07 cm/s
constexpr double tolerance_m_s = 0.0007;

struct Scratch {
  fs::path dir;
  Scratch() {
    dir = fs::temp_directory_path() / ("deflect-report-test-" + std::to_string(::getpid()) + "-" +
                                       std::to_string(std::random_device{}()));
    fs::create_directories(dir);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

struct FilledDb {
  std::string path;
  int runs = 0;
  int expected_successful = 0;
  int with_history = 0;
  std::vector<double> asymptotes_m_s;  // C1 of each finished run's synthetic history
};

// A campaign of 12 runs: 9 finished with ΔV(t) = C1 (1 − exp(−C2 (t + C3))) + noise (3 of them inside the
// target window), one stopped early, one failed, one still planned. Fits are real fit_history results.
FilledDb fill_database(const fs::path& dir) {
  FilledDb out;
  out.path = (dir / "campaign.sqlite").string();
  auto store = db::Store::open(out.path);
  store.acquire_writer_lock();
  db::CampaignRecord campaign;
  campaign.name = "report-test";
  campaign.seed = 7;
  campaign.axis_names = paper_axes;
  campaign.target_delta_v_m_s = target_m_s;
  campaign.target_tolerance_m_s = tolerance_m_s;
  const auto campaign_id = store.create_campaign(campaign);
  db::PhaseRecord phase;
  phase.campaign_id = campaign_id;
  phase.name = "strong intact rock";
  const auto phase_id = store.add_phase(phase);
  db::ScanRecord scan;
  scan.campaign_id = campaign_id;
  scan.phase_id = phase_id;
  scan.kind = "random";
  const auto scan_id = store.add_scan(scan);

  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 1e-5);  // [m/s]
  for (int k = 0; k < 12; ++k) {
    db::RunRecord run;
    run.campaign_id = campaign_id;
    run.scan_id = scan_id;
    run.parameters = {{"Y_s0_Pa", std::pow(10.0, 6.0 + 2.0 * u(rng))}, {"Y_d0_Pa", std::pow(10.0, 2.0 + 4.0 * u(rng))},
                      {"G_s0_Pa", std::pow(10.0, 8.0 + 3.0 * u(rng))}, {"G_d0_Pa", std::pow(10.0, 6.0 + 3.0 * u(rng))},
                      {"neg_P_min_Pa", std::pow(10.0, 1.0 + 7.0 * u(rng))}, {"neg_Pd_min_Pa", std::pow(10.0, -1.0 + 6.0 * u(rng))},
                      {"porosity", 0.05 + 0.65 * u(rng)}};
    const auto id = store.add_run(run);
    ++out.runs;
    if (k == 11) continue;  // stays planned
    db::JobInfo job;
    job.launcher = "local";
    job.host = "test";
    store.mark_submitted(id, job, (dir / ("run" + std::to_string(k))).string());
    store.mark_running(id, job);
    if (k == 10) {
      store.mark_failed(id, "simulation failed: non-finite density at step 12 </script><b>x</b>");
      continue;
    }
    // Three runs aim inside the window, the rest spread over −1 … −4 cm/s.
    // (the others keep at least 4 tolerances away from the target: −1.0 … −1.69 or −2.25 … −4.0 cm/s)
    const double miss = u(rng);
    const double c1 = k < 3 ? target_m_s + (k - 1) * 0.4 * tolerance_m_s
                            : (miss < 0.5 ? -0.010 - 0.0138 * miss : -0.0225 - 0.035 * (miss - 0.5));
    const double c2 = 0.8 + 0.4 * u(rng), c3 = 0.05;  // [1/s], [s]
    db::RunOutcome outcome;
    outcome.state = k == 9 ? db::RunState::stopped_early : db::RunState::finished;
    if (k == 9) outcome.reason = "ΔV∞ interval outside the target window";
    std::vector<double> t, dv;
    const int rows = k == 9 ? 25 : 60;
    for (int i = 0; i < rows; ++i) {
      db::HistorySample s;
      s.time_s = 0.1 * (i + 1);
      s.delta_v_m_s = c1 * (1.0 - std::exp(-c2 * (s.time_s + c3))) + noise(rng);
      s.beta = 2.0 + 30.0 * s.delta_v_m_s / c1 * std::abs(c1);
      s.asteroid_mass_kg = 3.5e10;
      s.step = i * 10;
      s.dt_s = 1e-4;
      t.push_back(s.time_s);
      dv.push_back(s.delta_v_m_s);
      outcome.history.push_back(s);
    }
    const auto fit = extrapolate::fit_history(t, dv);
    auto fit_record = campaign::fit_record(fit, "delta_v");
    db::MetricsRecord m;
    m.status = k == 9 ? "stopped" : "finished";
    m.delta_v_m_s = dv.back();
    m.delta_v_inf_m_s = fit.asymptote;
    m.delta_v_inf_stderr_m_s = fit.asymptote_stderr;
    m.beta = outcome.history.back().beta;
    m.beta_inf = 2.0 + 30.0 * std::abs(fit.asymptote);
    m.asteroid_mass_kg = 3.5e10;
    m.initial_asteroid_mass_kg = 3.5e10;
    m.crater_width_x_m = 40.0 / std::log10(run.parameters["Y_s0_Pa"]);
    m.crater_width_y_m = 38.0 / std::log10(run.parameters["Y_s0_Pa"]);
    m.crater_depth_m = 9.0 / std::log10(run.parameters["Y_s0_Pa"]);
    m.simulated_time_s = t.back();
    outcome.metrics = m;
    outcome.fits.push_back(fit_record);
    store.finish_run(id, outcome);
    ++out.with_history;
    if (outcome.state == db::RunState::finished && std::abs(fit.asymptote - target_m_s) <= tolerance_m_s) {
      ++out.expected_successful;
    }
    out.asymptotes_m_s.push_back(c1);
  }
  return out;
}

// The status line the page script writes into <div id="report-status"> (the script's own text, also in
// the DOM, never matches: it holds no digits after "plots=").
const std::regex report_status(R"(<div id="report-status"[^>]*>(REPORT-[A-Z-]+) plots=(\d+) slices=(\d+) errors=(\d+)</div>)");

bool chromium_available() { return ::access("/usr/bin/chromium", X_OK) == 0; }

struct Loaded {
  std::string dom, log;
  int exit_code = -1;
};
Loaded load_in_chromium(const fs::path& page, const fs::path& profile) {
  const auto r = campaign::detail::run_command({"/usr/bin/chromium", "--headless", "--disable-gpu", "--no-sandbox",
                                                "--enable-logging=stderr", "--v=0", "--user-data-dir=" + profile.string(),
                                                "--dump-dom", "file://" + page.string()},
                                               120);
  return {r.out, r.err, r.exit_code};
}

std::vector<std::string> console_lines(const std::string& log) {
  std::vector<std::string> lines;
  std::istringstream in(log);
  std::string line;
  while (std::getline(in, line)) {
    if (line.find(":CONSOLE") != std::string::npos || line.find("Uncaught") != std::string::npos) lines.push_back(line);
  }
  return lines;
}

}  // namespace

TEST_CASE("report data follow the database and the extrapolation library", "[report]") {
  Scratch scratch;
  const auto filled = fill_database(scratch.dir);
  db::OpenOptions read_only;
  read_only.read_only = true;
  read_only.create = false;
  const auto store = db::Store::open(filled.path, read_only);
  const auto data = campaign::report_data(store, store.only_campaign().id);
  REQUIRE(data.at("runs").size() == static_cast<std::size_t>(filled.runs));
  CHECK(data.at("successful_count") == filled.expected_successful);
  CHECK(filled.expected_successful == 3);
  CHECK(data.at("counts").at("finished") == 9);
  CHECK(data.at("counts").at("stopped_early") == 1);
  CHECK(data.at("counts").at("failed") == 1);
  CHECK(data.at("counts").at("planned") == 1);
  // Axes whose positive values span two decades or more are drawn in log10; porosity (0.05 … 0.7) is linear.
  int log_axes = 0;
  for (const auto& axis : data.at("axes")) {
    INFO(axis.dump());
    double lo = 1e300, hi = -1e300;
    for (const auto& run : store.runs(store.only_campaign().id)) {
      lo = std::min(lo, run.parameters.at(axis.at("name")));
      hi = std::max(hi, run.parameters.at(axis.at("name")));
    }
    CHECK(axis.at("min") == lo);
    CHECK(axis.at("max") == hi);
    CHECK(axis.at("log") == (lo > 0 && hi / lo >= 100));
    log_axes += axis.at("log").get<bool>() ? 1 : 0;
  }
  CHECK(log_axes >= 4);  // Y_d0, G_s0 … span 3–7 decades by construction
  CHECK(data.at("axes").back().at("log") == false);  // porosity
  // Each sampled fit curve is the fitted model itself: compare it with the history it was fitted to.
  double worst_fit_vs_history = 0.0;  // [m/s]
  for (const auto& run : data.at("runs")) {
    if (run.at("fit").is_null()) continue;
    const auto& fit = run.at("fit");
    const auto& history = run.at("history");
    REQUIRE(fit.at("t").size() == 120);
    const double t_last = history.at("t").back(), y_last = history.at("delta_v").back();
    // The curve sample nearest t_last (the curve spans 1.5 t_max in 119 steps).
    std::size_t nearest = 0;
    for (std::size_t k = 0; k < fit.at("t").size(); ++k) {
      if (std::abs(fit.at("t")[k].get<double>() - t_last) < std::abs(fit.at("t")[nearest].get<double>() - t_last)) nearest = k;
    }
    const double dt = fit.at("t")[nearest].get<double>() - t_last;
    const double slope = (fit.at("y")[nearest].get<double>() - fit.at("y")[nearest - 1].get<double>()) /
                         (fit.at("t")[nearest].get<double>() - fit.at("t")[nearest - 1].get<double>());
    worst_fit_vs_history = std::max(worst_fit_vs_history, std::abs(fit.at("y")[nearest].get<double>() - slope * dt - y_last));
    const bool in_window = std::abs(run.at("delta_v_best_m_s").get<double>() - target_m_s) <= tolerance_m_s;
    CHECK(run.at("successful") == (in_window && run.at("state") == "finished"));
  }
  std::cout << "report: largest |fit curve − history| at the last sample = " << worst_fit_vs_history * 100
            << " cm/s (history noise σ = 1e-3 cm/s)\n";
  CHECK(worst_fit_vs_history < 5e-5);  // 5 σ of the synthetic noise
}

TEST_CASE("report page is one self-contained file", "[report]") {
  Scratch scratch;
  const auto filled = fill_database(scratch.dir);
  campaign::ReportOptions options;
  options.db_path = filled.path;
  options.output_path = (scratch.dir / "report.html").string();
  const auto summary = campaign::write_report(options);
  CHECK(summary.runs == filled.runs);
  CHECK(summary.successful == filled.expected_successful);
  CHECK(summary.plots == 4 + filled.with_history);
  std::ifstream in(options.output_path);
  const std::string page((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::cout << "report: " << page.size() / 1024 << " KiB for " << filled.runs << " runs\n";
  CHECK(page.size() == summary.bytes);
  CHECK(page.size() < 400 * 1024);
  // Nothing is fetched: no external script, stylesheet, image or font; the only URL is the SVG namespace.
  CHECK(page.find("<script src") == std::string::npos);
  CHECK(page.find("<link") == std::string::npos);
  const std::regex url(R"(https?://[^"' )]+)");
  for (auto it = std::sregex_iterator(page.begin(), page.end(), url); it != std::sregex_iterator(); ++it) {
    INFO(it->str());
    CHECK(it->str() == "http://www.w3.org/2000/svg");
  }
  // A run's text (the failed run's reason holds "</script>") cannot close the data block early.
  std::size_t closings = 0;
  for (auto at = page.find("</script>"); at != std::string::npos; at = page.find("</script>", at + 1)) ++closings;
  CHECK(closings == 2);  // the data block and the script
}

TEST_CASE("report slices: the truth run, the best match and --runs, the page growing within its bound", "[report][slice]") {
  Scratch scratch;
  const auto filled = fill_database(scratch.dir);
  campaign::ReportOptions options;
  options.db_path = filled.path;
  options.output_path = (scratch.dir / "report.html").string();
  const auto without = campaign::write_report(options);
  CHECK(without.slices == 0);  // the best run's folder holds no snapshots: a note, no picture

  const test::SyntheticRun synthetic;
  for (const char* dir : {"truth", "run0", "run1", "run2", "run5"}) synthetic.write(scratch.dir / dir);
  options.truth_run_dir = (scratch.dir / "truth").string();
  db::OpenOptions read_only;
  read_only.read_only = true;
  read_only.create = false;
  std::int64_t run5 = 0;
  {
    const auto store = db::Store::open(filled.path, read_only);
    for (const auto& run : store.runs(store.only_campaign().id))
      if (fs::path(run.run_dir).filename() == "run5") run5 = run.id;
  }
  REQUIRE(run5 > 0);
  options.slice_runs = {run5};
  const auto with = campaign::write_report(options);
  CHECK(with.slices == 3 * 2 * 4);  // truth, best, run 5: 2 snapshot times × 4 fields each
  std::ifstream in(options.output_path);
  const std::string page((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t bound = static_cast<std::size_t>(with.slices) * campaign::slice_svg_bound(options.slice_max_marks) + 4096;
  std::cout << "report slices: " << with.slices << " pictures add " << (with.bytes - without.bytes) / 1024 << " KiB (bound "
            << bound / 1024 << " KiB)\n";
  CHECK(with.bytes - without.bytes <= bound);
  CHECK(page.find("<h3>truth run</h3>") < page.find("<h3>best successful run"));
  CHECK(page.find("<h3>run " + std::to_string(run5) + "</h3>") != std::string::npos);
  CHECK(page.find("data-pictures=\"24\"") != std::string::npos);
  // Still one file: the pictures are markup, not another script or a fetched image.
  CHECK(page.find("<img") == std::string::npos);
  std::size_t closings = 0;
  for (auto at = page.find("</script>"); at != std::string::npos; at = page.find("</script>", at + 1)) ++closings;
  CHECK(closings == 2);

  options.slice_runs = {999};
  CHECK_THROWS_WITH(campaign::write_report(options), Catch::Contains("--runs: no run 999"));
  options.slice_runs = {1, 2, 3, 4, 5};
  CHECK_THROWS_WITH(campaign::write_report(options), Catch::Contains("at most 4 runs"));
}

TEST_CASE("report page loads in headless Chromium with every plot and no console error", "[report][browser]") {
  if (!chromium_available()) {
    WARN("SKIPPED: /usr/bin/chromium is not installed (Debian package chromium)");
    return;
  }
  Scratch scratch;
  const auto filled = fill_database(scratch.dir);
  campaign::ReportOptions options;
  options.db_path = filled.path;
  options.output_path = (scratch.dir / "report.html").string();
  // Snapshots for the truth and the runs that can be the best match: 2 times × 4 fields each.
  const test::SyntheticRun synthetic;
  for (const char* dir : {"truth", "run0", "run1", "run2"}) synthetic.write(scratch.dir / dir);
  options.truth_run_dir = (scratch.dir / "truth").string();
  const auto summary = campaign::write_report(options);
  CHECK(summary.slices == 2 * 2 * 4);
  const auto loaded = load_in_chromium(options.output_path, scratch.dir / "profile");
  REQUIRE(loaded.exit_code == 0);
  const auto console = console_lines(loaded.log);
  for (const auto& line : console) std::cout << "console: " << line << "\n";
  CHECK(console.empty());
  std::smatch status;
  REQUIRE(std::regex_search(loaded.dom, status, report_status));
  std::cout << "report in Chromium: " << status.str(0) << " (expected plots=" << summary.plots << ")\n";
  CHECK(status.str(1) == "REPORT-OK");
  CHECK(std::stoi(status.str(2)) == summary.plots);
  CHECK(std::stoi(status.str(3)) == summary.slices);  // each present, laid out and holding squares
  CHECK(std::stoi(status.str(4)) == 0);
  // The pictures in the DOM: the truth run's first, then the best run's, each with its squares.
  const std::regex slice_svg(R"re(<svg[^>]*class="slice"[^>]*data-marks="(\d+)")re");
  int slices = 0;
  for (auto it = std::sregex_iterator(loaded.dom.begin(), loaded.dom.end(), slice_svg); it != std::sregex_iterator(); ++it) {
    ++slices;
    // The layer through the impact point (11 × 11) and the impactor (t = 0) or the 3 ejecta (later).
    CHECK((std::stoi((*it)[1]) == 11 * 11 + 1 || std::stoi((*it)[1]) == 11 * 11 + 3));
  }
  CHECK(slices == summary.slices);
  CHECK(loaded.dom.find("<h3>truth run</h3>") < loaded.dom.find("<h3>best successful run"));
  // The plots are in the DOM with content: one <svg class="plot"> each, lines and markers drawn.
  const std::regex svg_plot(R"(<svg[^>]*class="plot")");
  const auto svgs = std::distance(std::sregex_iterator(loaded.dom.begin(), loaded.dom.end(), svg_plot), std::sregex_iterator());
  CHECK(svgs == summary.plots);
  const std::regex path(R"(<path d="M)");
  const auto paths = std::distance(std::sregex_iterator(loaded.dom.begin(), loaded.dom.end(), path), std::sregex_iterator());
  const std::regex circle("<circle");
  const auto circles = std::distance(std::sregex_iterator(loaded.dom.begin(), loaded.dom.end(), circle), std::sregex_iterator());
  std::cout << "report in Chromium: " << svgs << " plots, " << paths << " lines, " << circles << " markers\n";
  // Lines: per run with history 2 in the overlay + 2 in its panel (history, fit), 1 in parallel coordinates
  // per run with parameters and ΔV.
  CHECK(paths >= 4 * filled.with_history + filled.with_history);
  // Markers: ΔV∞ vs β (one per run with both) + crater width per run.
  CHECK(circles >= 2 * filled.with_history);
  // The successful set is in the table, one row each.
  const std::regex success_row(R"(<tr class="success">)");
  const auto rows = std::distance(std::sregex_iterator(loaded.dom.begin(), loaded.dom.end(), success_row), std::sregex_iterator());
  CHECK(rows == 2 * filled.expected_successful);  // in the successful table and in the all-runs table
}

TEST_CASE("report browser check notices a script error (control)", "[report][browser]") {
  if (!chromium_available()) {
    WARN("SKIPPED: /usr/bin/chromium is not installed (Debian package chromium)");
    return;
  }
  Scratch scratch;
  // Data of the wrong shape make the script throw: the check must see it, or it proves nothing.
  const auto page = campaign::report_html({{"title", "broken"}, {"campaign", nlohmann::json::object()}, {"runs", 5}});
  const auto path = scratch.dir / "broken.html";
  std::ofstream(path) << page;
  const auto loaded = load_in_chromium(path, scratch.dir / "profile");
  const auto console = console_lines(loaded.log);
  std::cout << "control: " << console.size() << " console line(s); first: " << (console.empty() ? "-" : console[0]) << "\n";
  CHECK_FALSE(console.empty());
  std::smatch status;
  REQUIRE(std::regex_search(loaded.dom, status, report_status));
  std::cout << "control: status " << status.str(0) << "\n";
  CHECK(status.str(1) != "REPORT-OK");
  CHECK(std::stoi(status.str(4)) > 0);
}
