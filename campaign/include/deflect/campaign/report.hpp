#pragma once
// `deflect report --db X.sqlite -o report.html`: one self-contained HTML page (inline SVG and JavaScript,
// no network) drawing a campaign from its database, opened read-only (docs/report.md):
//  - ΔV(t) of every run with its extrapolation fit, the target band shaded;
//  - parallel coordinates of the campaign's inputs (the seven material parameters) → ΔV∞, each line
//    coloured by ΔV∞ − target;
//  - ΔV∞ against β∞, coloured by porosity;
//  - crater width and depth against Y_s0;
//  - the table of successful parameter sets (ΔV∞ within target ± tolerance) and of all runs;
//  - slices through the impact point along the impactor's path (campaign/slice.hpp) of the truth run
//    (truth_run_dir), the best-matching run and the runs of slice_runs: damage, porosity, speed and
//    the ejecta flag at up to slice_times snapshot times, as inline SVG.
#include "deflect/db/store.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace deflect::campaign {

struct ReportOptions {
  std::string db_path;
  std::string output_path = "report.html";
  std::string campaign;        // name; empty: the database's only campaign
  int curve_points = 120;      // samples per fitted ΔV(t) curve
  double fit_extend = 1.5;     // fitted curves are drawn to this multiple of the last history time
  int max_history_points = 200;  // histories longer than this are thinned evenly (first and last kept)
  int plot_digits = 5;         // significant digits of the plotted series (histories, fit curves)
  std::string truth_run_dir;   // a run folder drawn first as "truth run" (deflect demo sets it)
  std::vector<std::int64_t> slice_runs;  // further runs to slice (`--runs`), at most max_slice_runs
  int slice_times = 3;         // snapshot times per sliced run (first and last included); 0: no slices
  int slice_max_marks = 800;   // squares per picture; more particles are averaged onto cells
  static constexpr int max_slice_runs = 4;
};

/// Slice pictures per run (label, run folder, notes, pictures with their SVG) for report_html's
/// "slices" section. The page grows by at most
///   (truth + best + slice_runs) × 4 fields × slice_times × slice_svg_bound(slice_max_marks) bytes.
/// Throws std::invalid_argument for a run of slice_runs that is not in the campaign.
nlohmann::json report_slices(const db::Store& store, const nlohmann::json& data, const ReportOptions& options);

/// Everything the page draws, as plain JSON (documented in docs/report.md); fit curves are sampled here
/// with deflect::extrapolate::evaluate so the page needs no model formulas.
nlohmann::json report_data(const db::Store& store, std::int64_t campaign_id, const ReportOptions& options = {});

/// The page for that data: HTML + CSS + the plotting script, the data inlined as JSON.
std::string report_html(const nlohmann::json& data);

struct ReportSummary {
  int runs = 0;
  int successful = 0;
  int plots = 0;  // SVG plots the page will draw: 4 figures + one small ΔV(t) panel per run with history
  int slices = 0;  // slice pictures in the page
  std::size_t bytes = 0;
};
/// Opens the database read-only, builds the page and writes it atomically to options.output_path.
ReportSummary write_report(const ReportOptions& options);

/// Adds the `report` subcommand to the `deflect` command line. It runs as a CLI11 callback; a failure
/// prints the error and ends the parse with CLI::RuntimeError (exit 2 for a missing/foreign database,
/// 1 otherwise).
void register_report_command(CLI::App& app);

}  // namespace deflect::campaign
