// `deflect demo`: truth run → observation → inverse campaign → truth check (docs/demo.md).
#include "deflect/campaign/demo.hpp"

#include "deflect/campaign/campaign.hpp"
#include "deflect/campaign/config.hpp"
#include "deflect/campaign/plan.hpp"
#include "deflect/campaign/query.hpp"
#include "deflect/campaign/report.hpp"
#include "deflect/db/store.hpp"
#include "deflect/extrapolate/history_fit.hpp"
#include "deflect/solver/config.hpp"
#include "deflect/solver/output.hpp"
#include "deflect/solver/run.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <set>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>

namespace deflect::campaign {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

void write_json_atomically(const fs::path& path, const nlohmann::json& document) {
  const fs::path temporary = path.string() + ".tmp";
  {
    std::ofstream out(temporary);
    out << document.dump(2) << "\n";
    if (!out) throw std::runtime_error("cannot write " + temporary.string());
  }
  fs::rename(temporary, path);
}

// Relative shape files of the template resolve against the config's folder and the folders above it
// (configs/ names "configs/shapes/..." relative to the repository), then the working directory; the
// derived campaign config lives in the output folder, so they are made absolute here.
void make_files_absolute(nlohmann::json& node, const fs::path& config_dir) {
  if (node.is_object() || node.is_array()) {
    for (auto& child : node) make_files_absolute(child, config_dir);
    return;
  }
  if (!node.is_string()) return;
  const fs::path path(node.get<std::string>());
  if (path.empty() || path.is_absolute() || !path.has_extension()) return;
  std::vector<fs::path> bases;
  // A bare file name has an empty parent path: its folder is the working directory.
  for (fs::path dir = config_dir.empty() ? fs::current_path() : fs::absolute(config_dir); !dir.empty();
       dir = dir.parent_path()) {
    bases.push_back(dir);
    if (dir == dir.root_path()) break;
  }
  bases.push_back(fs::current_path());
  for (const auto& base : bases) {
    std::error_code ec;
    if (fs::is_regular_file(base / path, ec)) {
      node = fs::absolute(base / path).lexically_normal().string();
      return;
    }
  }
}

struct Truth {
  std::vector<double> parameters;  // in the campaign's axis order
  double tolerance_fraction = 0.05;
  double tolerance_floor_m_s = 0.0;
};

Truth read_truth(const nlohmann::json& document, const std::string& file, const std::vector<std::string>& axes) {
  if (!document.contains("truth")) throw solver::ConfigError(file + ": /truth: expected an object (required by deflect demo)");
  solver::ConfigSection truth(document.at("truth"), file, "/truth");
  Truth t;
  auto parameters = truth.section("parameters");
  for (const auto& axis : axes) t.parameters.push_back(parameters.number(axis, -1e300, 1e300));
  parameters.finish();
  t.tolerance_fraction = truth.number("tolerance_fraction", t.tolerance_fraction, 0.0, 1.0, false);
  t.tolerance_floor_m_s = truth.number("tolerance_floor_m_s", t.tolerance_floor_m_s, 0.0, 1e6);
  truth.text("description", "");
  truth.finish();
  return t;
}

// The value the campaign judges a run by: ΔV∞ of a trustworthy fit, else ΔV at the end of the run.
std::pair<double, bool> observed_delta_v(const std::string& run_dir, const nlohmann::json& result) {
  const auto history = solver::output::read_history_csv((fs::path(run_dir) / "history.h5").string());
  std::size_t time_column = history.names.size(), dv_column = history.names.size();
  for (std::size_t k = 0; k < history.names.size(); ++k) {
    if (history.names[k] == "time") time_column = k;
    if (history.names[k] == "delta_v") dv_column = k;
  }
  if (time_column == history.names.size() || dv_column == history.names.size())
    throw std::runtime_error(run_dir + ": history has no time or delta_v column");
  std::vector<double> times, values;
  for (const auto& row : history.rows) {
    if (!times.empty() && row[time_column] <= times.back()) continue;
    times.push_back(row[time_column]);
    values.push_back(row[dv_column]);
  }
  const auto fit = extrapolate::fit_history(times, values);
  if (fit.trustworthy && std::isfinite(fit.asymptote)) return {fit.asymptote, true};
  return {result.at("metrics").at("delta_v_m_s").get<double>(), false};
}

nlohmann::json run_truth(const CampaignConfig& config, const Truth& truth, const fs::path& truth_dir, std::ostream& out) {
  const fs::path result_path = truth_dir / "result.json";
  if (fs::exists(result_path)) {
    std::ifstream in(result_path);
    const auto result = nlohmann::json::parse(in);
    if (result.value("status", "") == "finished") {
      out << "[demo] truth run already finished in " << truth_dir.string() << " (reused)\n";
      return result;
    }
  }
  fs::create_directories(truth_dir);
  write_json_atomically(truth_dir / "run.json", make_run_spec(config, truth.parameters));
  solver::SolveRequest request;
  request.spec_path = (truth_dir / "run.json").string();
  request.out_dir = truth_dir.string();
  request.restart = fs::exists(truth_dir / "checkpoint");
  request.progress = true;
  const auto start = Clock::now();
  const auto solved = solver::solve(request, MPI_COMM_SELF);
  if (solved.status != solver::RunStatus::finished)
    throw std::runtime_error("the truth run did not finish: " + solved.reason + " (" + truth_dir.string() + ")");
  out << "[demo] truth run finished in " << std::fixed << std::setprecision(1) << seconds_since(start) << " s ("
      << solved.result.value("particles", 0) << " particles, " << solved.result.value("steps", 0) << " steps)\n";
  return solved.result;
}

std::vector<TruthCheck> check_truth(const QueryResult& successful, const std::vector<std::string>& axes,
                                    const Truth& truth) {
  std::vector<TruthCheck> checks;
  if (successful.rows.empty()) return checks;
  for (std::size_t a = 0; a < axes.size(); ++a) {
    TruthCheck check{axes[a], truth.parameters[a], std::numeric_limits<double>::infinity(),
                     -std::numeric_limits<double>::infinity(), false, {}, {}};
    for (const auto& row : successful.rows) {
      const double value = row.run.parameters.at(axes[a]);
      check.successful_min = std::min(check.successful_min, value);
      check.successful_max = std::max(check.successful_max, value);
    }
    check.inside = check.truth >= check.successful_min && check.truth <= check.successful_max;
    checks.push_back(check);
  }
  return checks;
}

// Which edge run tested which axis side: the edge scans' summaries list their points and sides.
// min_edge/max_edge: the verdict of the "edges" scan's run; *_confirming: successes among it and
// the edge-step probes of that side.
void add_edge_verdicts(std::vector<TruthCheck>& checks, const db::Store& store, const db::CampaignRecord& campaign,
                       const std::vector<QueryRow>& rows) {
  for (const auto& scan : store.scans(campaign.id)) {
    if ((scan.kind != "edges" && scan.kind != "edge_steps") || !scan.surrogate.contains("edges") ||
        !scan.surrogate.contains("edge_points"))
      continue;
    const auto& points = scan.surrogate.at("edge_points");
    for (const auto& edge : scan.surrogate.at("edges")) {
      if (!edge.contains("pick")) continue;  // an edge step that was not probed (its status says why)
      const auto pick = edge.at("pick").get<std::size_t>();
      if (pick >= points.size()) continue;
      std::string verdict;
      for (const auto& row : rows) {
        if (row.run.scan_id != scan.id) continue;
        bool same = true;
        for (std::size_t a = 0; a < campaign.axis_names.size() && same; ++a)
          same = row.run.parameters.at(campaign.axis_names[a]) == points.at(pick).at(a).get<double>();
        if (same) verdict = row.run.state == db::RunState::finished ? row.verdict : db::to_string(row.run.state);
      }
      const bool low = edge.at("side") == "min";
      for (auto& check : checks) {
        if (check.axis != edge.at("axis").get<std::string>()) continue;
        // The verdict of the run at the surrogate's predicted edge; edge-step probes only count.
        if (scan.kind == "edges") (low ? check.min_edge : check.max_edge) = verdict.empty() ? "not run" : verdict;
        if (verdict == "success") ++(low ? check.min_confirming : check.max_confirming);
      }
    }
  }
}

// The tested extent of each edge (plan.hpp edge_brackets, in the last phase's space): where the
// nearest run beyond the outermost success on its line did not succeed, else the search bound.
void add_edge_brackets(std::vector<TruthCheck>& checks, const db::CampaignRecord& campaign,
                       const std::vector<QueryRow>& rows, const sampling::ParameterSpace& space) {
  std::vector<KnownRun> known;
  for (const auto& row : rows) {
    if (row.run.rerun_of) continue;
    KnownRun k;
    for (const auto& axis : campaign.axis_names) k.parameters.push_back(row.run.parameters.at(axis));
    k.learned = db::is_final(row.run.state) || row.run.state == db::RunState::failed;  // the campaign has ended
    k.success = row.success;
    known.push_back(std::move(k));
  }
  for (const EdgeBracket& bracket : edge_brackets(space, known)) {
    if (bracket.axis >= checks.size() || !bracket.outermost) continue;
    TruthCheck& check = checks[bracket.axis];
    const double bound = space.to_physical(bracket.axis, bracket.direction < 0 ? 0.0 : 1.0);
    const double outer = bracket.beyond_unit ? space.to_physical(bracket.axis, *bracket.beyond_unit) : bound;
    (bracket.direction < 0 ? check.outer_min : check.outer_max) = outer;
    (bracket.direction < 0 ? check.min_bracketed : check.max_bracketed) = bracket.beyond_unit.has_value();
  }
  for (auto& check : checks) check.inside_outer = check.truth >= check.outer_min && check.truth <= check.outer_max;
}

nlohmann::json to_json(const DemoSummary& summary) {
  nlohmann::json checks = nlohmann::json::array();
  for (const auto& c : summary.truth_checks)
    checks.push_back({{"axis", c.axis}, {"truth", c.truth}, {"successful_min", c.successful_min},
                      {"successful_max", c.successful_max}, {"inside", c.inside},
                      {"min_edge", c.min_edge}, {"max_edge", c.max_edge}, {"outer_min", c.outer_min},
                      {"outer_max", c.outer_max}, {"min_bracketed", c.min_bracketed}, {"max_bracketed", c.max_bracketed},
                      {"min_confirming_runs", c.min_confirming}, {"max_confirming_runs", c.max_confirming},
                      {"inside_outer", c.inside_outer}});
  nlohmann::json scans = nlohmann::json::array();
  for (const auto& [id, scan] : summary.scans)
    scans.push_back({{"scan_id", id}, {"runs", scan.runs}, {"successes", scan.successes},
                     {"stopped_early", scan.stopped_early}});
  return {{"observed_delta_v_m_s", summary.observed_delta_v_m_s},
          {"tolerance_m_s", summary.tolerance_m_s},
          {"observed_is_extrapolated", summary.observed_is_extrapolated},
          {"runs", summary.runs},
          {"successes", summary.successes},
          {"truth_checks", checks},
          {"truth_inside_ranges", summary.truth_inside_ranges},
          {"truth_inside_outer_ranges", summary.truth_inside_outer_ranges},
          {"nearest_success_distance", std::isfinite(summary.nearest_success_distance)
                                           ? nlohmann::json(summary.nearest_success_distance)
                                           : nlohmann::json(nullptr)},
          {"scans", scans},
          {"simulated_time_saved_s", summary.simulated_time_saved_s},
          {"db_path", summary.db_path},
          {"report_path", summary.report_path},
          {"wall_time_s", summary.wall_time_s}};
}

// --fresh: deletes what an earlier demo wrote into `out_dir`, and refuses (before deleting anything)
// when the folder holds anything else: `--out ~ --fresh` must not empty a home folder.
void remove_demo_outputs(const fs::path& out_dir) {
  static const std::set<std::string> ours{"truth",     "runs",        "campaign.json",    "campaign.json.tmp",
                                          "demo.sqlite", "demo.sqlite-wal", "demo.sqlite-shm", "demo.sqlite-journal",
                                          "report.html", "report.html.tmp", "demo_summary.json", "demo_summary.json.tmp"};
  std::error_code ec;
  if (!fs::exists(out_dir, ec)) return;
  if (!fs::is_directory(out_dir, ec)) throw solver::ConfigError(out_dir.string() + ": --out names a file, expected a folder");
  std::vector<fs::path> found;
  for (const auto& entry : fs::directory_iterator(out_dir)) {
    if (!ours.count(entry.path().filename().string()))
      throw solver::ConfigError(entry.path().string() +
                                ": not written by deflect demo; --fresh deletes only the demo's own files: move it "
                                "away or choose another --out");
    found.push_back(entry.path());
  }
  for (const auto& path : found) fs::remove_all(path);
}

}  // namespace

DemoSummary run_demo(const DemoOptions& options, std::ostream& out) {
  const auto start = Clock::now();
  const fs::path out_dir = fs::absolute(options.out_dir);
  if (options.fresh) remove_demo_outputs(out_dir);
  fs::create_directories(out_dir);

  nlohmann::json document = solver::read_json_file(options.config_path);
  make_files_absolute(document, fs::path(options.config_path).parent_path());
  // The campaign never sees the truth: it is removed before anything campaign-side reads the file.
  nlohmann::json campaign_document = document;
  campaign_document.erase("truth");
  if (!campaign_document.contains("campaign") || !campaign_document["campaign"].is_object())
    throw solver::ConfigError(options.config_path + ": /campaign: expected an object (required by deflect demo)");
  // Target unknown until the truth run: a placeholder window lets the config be validated first.
  campaign_document["campaign"]["target"] = {{"delta_v_m_s", 0.0}, {"tolerance_m_s", 1.0}};
  const auto provisional = campaign_config_from_json(campaign_document, options.config_path);
  const Truth truth = read_truth(document, options.config_path, provisional.axis_names);

  DemoSummary summary;
  out << "[demo] step 1/3: truth run with hidden parameters\n";
  const auto truth_result = run_truth(provisional, truth, out_dir / "truth", out);
  const auto [observed, extrapolated] = observed_delta_v((out_dir / "truth").string(), truth_result);
  summary.observed_delta_v_m_s = observed;
  summary.observed_is_extrapolated = extrapolated;
  summary.tolerance_m_s = std::max(truth.tolerance_fraction * std::abs(observed), truth.tolerance_floor_m_s);
  out << std::setprecision(6) << std::defaultfloat << "[demo] observed dV = " << observed << " m/s ("
      << (extrapolated ? "extrapolated dV_inf" : "value at t_end, no trustworthy fit") << "), target window +- "
      << summary.tolerance_m_s << " m/s\n";

  out << "[demo] step 2/3: inverse campaign (the truth section is not in its config)\n";
  campaign_document["campaign"]["target"] = {{"delta_v_m_s", observed}, {"tolerance_m_s", summary.tolerance_m_s}};
  campaign_document["campaign"]["runs_dir"] = (out_dir / "runs").string();
  const fs::path campaign_path = out_dir / "campaign.json";
  summary.db_path = (out_dir / "demo.sqlite").string();
  if (!fs::exists(summary.db_path)) {
    write_json_atomically(campaign_path, campaign_document);
    create_campaign(campaign_path.string(), summary.db_path);
  } else {
    out << "[demo] resuming the campaign in " << summary.db_path << "\n";
  }
  RunOptions run_options;
  run_options.db_path = summary.db_path;
  run_options.cores = options.cores;
  run_options.log = &out;
  const auto campaign_summary = run_campaign(run_options);
  print_summary(out, campaign_summary);

  out << "[demo] step 3/3: successful parameter sets\n";
  {
    const auto store = db::Store::open(summary.db_path, db::OpenOptions{.read_only = true, .writer_lock = false});
    QueryOptions query;
    query.successful_only = true;
    const auto successful = run_query(store, query);
    write_query_result(out, successful, OutputFormat::table);
    summary.runs = campaign_summary.runs;
    summary.successes = static_cast<int>(successful.rows.size());
    summary.truth_checks = check_truth(successful, provisional.axis_names, truth);
    const auto campaign_record = select_campaign(store, "");
    const auto rows = load_rows(store, campaign_record);
    add_edge_verdicts(summary.truth_checks, store, campaign_record, rows);
    add_edge_brackets(summary.truth_checks, campaign_record, rows, provisional.phases.back().space);
    for (const auto& row : rows) {
      auto& scan = summary.scans[row.run.scan_id];
      ++scan.runs;
      scan.successes += row.success ? 1 : 0;
      scan.stopped_early += row.run.state == db::RunState::stopped_early ? 1 : 0;
    }
    summary.simulated_time_saved_s = campaign_summary.simulated_time_saved_s;
    summary.truth_inside_ranges = !summary.truth_checks.empty();
    summary.truth_inside_outer_ranges = summary.truth_inside_ranges;
    for (const auto& check : summary.truth_checks) {
      summary.truth_inside_ranges &= check.inside;
      summary.truth_inside_outer_ranges &= check.inside_outer;
    }
    // Distance in the unit cube of phase 1's space: how close the campaign came to the truth itself.
    const auto& space = provisional.phases.front().space;
    const Eigen::VectorXd truth_unit = space.to_unit(truth.parameters);
    summary.nearest_success_distance = std::numeric_limits<double>::infinity();
    for (const auto& row : successful.rows) {
      std::vector<double> p;
      for (const auto& axis : provisional.axis_names) p.push_back(row.run.parameters.at(axis));
      summary.nearest_success_distance = std::min(summary.nearest_success_distance, (space.to_unit(p) - truth_unit).norm());
    }
  }
  ReportOptions report;
  report.db_path = summary.db_path;
  report.output_path = (out_dir / "report.html").string();
  report.truth_run_dir = (out_dir / "truth").string();  // its slices beside the best run's
  write_report(report);
  summary.report_path = report.output_path;
  summary.wall_time_s = seconds_since(start);

  out << "\n[demo] truth check (is each hidden parameter inside the range of the successful sets?)\n";
  if (summary.truth_checks.empty()) {
    out << "  no successful parameter set: the truth cannot be bracketed (run more scans: deflect campaign run --db "
        << summary.db_path << ")\n";
  }
  for (const auto& check : summary.truth_checks) {
    out << "  " << std::left << std::setw(16) << check.axis << std::right << " truth " << std::setw(12)
        << check.truth << "  successful range [" << check.successful_min << ", " << check.successful_max << "]  "
        << (check.inside ? "inside" : "OUTSIDE");
    if (!check.min_edge.empty() || !check.max_edge.empty())
      out << "  (edge runs: low " << (check.min_edge.empty() ? "-" : check.min_edge) << ", high "
          << (check.max_edge.empty() ? "-" : check.max_edge) << "; confirming " << check.min_confirming << " low, "
          << check.max_confirming << " high)";
    // On the line through each outermost success the edge lies between it and the outer value.
    out << "\n" << std::setw(34) << "" << "edge brackets: low [" << check.outer_min
        << (check.min_bracketed ? " miss" : " bound") << ", " << check.successful_min << "], high ["
        << check.successful_max << ", " << check.outer_max << (check.max_bracketed ? " miss" : " bound") << "]  "
        << (check.inside_outer ? "inside" : "OUTSIDE") << "\n";
  }
  if (!summary.truth_checks.empty()) {
    out << "  truth inside every range: " << (summary.truth_inside_ranges ? "yes" : "no")
        << "; inside every tested edge bracket: " << (summary.truth_inside_outer_ranges ? "yes" : "no")
        << "; nearest successful set at unit-cube distance " << summary.nearest_success_distance << "\n";
  }
  out << "[demo] " << summary.successes << " successful of " << summary.runs << " runs; wall time " << std::fixed
      << std::setprecision(0) << summary.wall_time_s << " s\n";
  write_json_atomically(out_dir / "demo_summary.json", to_json(summary));
  out << "[demo] summary:  " << (out_dir / "demo_summary.json").string() << "\n";
  out << "[demo] database: " << summary.db_path << "\n[demo] report:   " << summary.report_path << "\n";
  return summary;
}

void add_demo_command(CLI::App& app) {
  auto options = std::make_shared<DemoOptions>();
  auto* demo = app.add_subcommand("demo", "Hidden-truth inverse test: truth run, inverse campaign, truth check");
  demo->add_option("--config", options->config_path, "Demo config (a campaign config with a \"truth\" section)")
      ->check(CLI::ExistingFile);
  demo->add_option("--out", options->out_dir, "Output folder (truth run, runs, database, report)");
  demo->add_option("--cores", options->cores, "Core budget of the local launcher")->check(CLI::Range(1, 4096));
  demo->add_flag("--fresh", options->fresh, "Delete the output folder first instead of resuming");
  demo->callback([options] {
    try {
      run_demo(*options, std::cout);
    } catch (const solver::ConfigError& e) {
      std::cerr << "deflect: config error: " << e.what() << "\n";
      throw CLI::RuntimeError(2);
    } catch (const std::exception& e) {
      std::cerr << "deflect: demo failed: " << e.what() << "\n";
      throw CLI::RuntimeError(1);
    }
  });
}

}  // namespace deflect::campaign
