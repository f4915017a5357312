// Command-line side of `deflect campaign new|run` and `deflect extrapolate` (docs/campaign.md).
#include "deflect/campaign/campaign.hpp"
#include "deflect/campaign/cost.hpp"
#include "deflect/campaign/rerun.hpp"
#include "cli/cli_support.hpp"

#include "deflect/extrapolate/history_fit.hpp"
#include "deflect/solver/config.hpp"
#include "deflect/solver/output.hpp"
#include "deflect/solver/run.hpp"
#include "deflect/solver/run_estimate.hpp"
#include "deflect/sampling/designs.hpp"
#include "deflect/sampling/random.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>

namespace deflect::campaign {

namespace cli_support {

void reporting_errors(const std::function<void()>& body) {
  try {
    body();
  } catch (const CLI::Error&) {
    throw;
  } catch (const solver::ConfigError& e) {
    std::cerr << "deflect: config error: " << e.what() << "\n";
    throw CLI::RuntimeError(2);
  } catch (const std::invalid_argument& e) {
    std::cerr << "deflect: " << e.what() << "\n";
    throw CLI::RuntimeError(2);
  } catch (const std::exception& e) {
    std::cerr << "deflect: error: " << e.what() << "\n";
    throw CLI::RuntimeError(1);
  }
}

CLI::App* campaign_group(CLI::App& app) {
  try {
    return app.get_subcommand("campaign");
  } catch (const CLI::OptionNotFound&) {
    auto* group = app.add_subcommand("campaign", "Create, run and inspect campaigns");
    group->require_subcommand(1);  // `deflect campaign` alone is a usage error, not a silent success
    return group;
  }
}

}  // namespace cli_support

using cli_support::campaign_group;
using cli_support::reporting_errors;

namespace {

namespace fs = std::filesystem;

struct LoadedHistory {
  solver::output::HistoryData data;
  std::string file;  // the file the rows came from
  bool csv = false;  // rows are lines 2, 3, ... of `file`
};

LoadedHistory read_any_history(const std::string& path) {
  fs::path p(path);
  if (fs::is_directory(p)) {
    p /= "history.h5";
    if (!fs::exists(p) && !fs::exists(solver::output::history_csv_path_for(p.string())))
      throw std::invalid_argument(path + ": no history.h5 or history.h5.csv in this folder (expected a run folder)");
  }
  if (p.extension() == ".csv") return {solver::output::read_history_csv(p.string()), p.string(), true};
  const fs::path csv = solver::output::history_csv_path_for(p.string());
  try {
    return {solver::output::read_history(p.string()), p.string(), false};
  } catch (const std::exception&) {
    if (fs::exists(csv)) return {solver::output::read_history_csv(csv.string()), csv.string(), true};
    throw;
  }
}

void extrapolate_command(const std::string& path, const std::string& quantity, bool json) {
  const auto loaded = read_any_history(path);
  const auto& data = loaded.data;
  const auto column = [&](const std::string& name) -> std::optional<std::size_t> {
    const auto it = std::find(data.names.begin(), data.names.end(), name);
    if (it == data.names.end()) return std::nullopt;
    return static_cast<std::size_t>(it - data.names.begin());
  };
  const auto t = column("time") ? column("time") : column("t");
  const auto y = column(quantity);
  if (!t || !y) throw std::invalid_argument(path + ": the history has no 'time' or '" + quantity + "' column");
  std::vector<double> times, values;
  for (std::size_t r = 0; r < data.rows.size(); ++r) {
    const auto& row = data.rows[r];
    if (row.size() <= std::max(*t, *y)) continue;
    // A broken row is named, not averaged away: the fit would be of a run that went wrong.
    for (const auto column : {*t, *y}) {
      if (std::isfinite(row[column])) continue;
      throw std::invalid_argument(loaded.file + ": " + (loaded.csv ? "line " + std::to_string(r + 2) : "row " + std::to_string(r + 1)) +
                                  ": " + data.names[column] + " is not finite (" + std::to_string(row[column]) +
                                  "); the run broke down there, so its history cannot be extrapolated");
    }
    if (!times.empty() && row[*t] <= times.back()) continue;
    times.push_back(row[*t]);
    values.push_back(row[*y]);
  }
  const auto fit = extrapolate::fit_history(times, values);
  if (json) {
    nlohmann::json out = extrapolate::to_json(fit);
    out["quantity"] = quantity;
    out["history"] = path;
    std::cout << out.dump() << "\n";
    return;
  }
  const std::string unit = quantity == "delta_v" ? " m/s" : "";
  std::cout << std::setprecision(6) << quantity << "(inf) = " << fit.asymptote << " +- " << fit.asymptote_stderr << unit
            << "  (" << (fit.chosen ? extrapolate::model_name(fit.chosen->model) : "no fit") << ", " << fit.point_count
            << " samples to t = " << fit.t_max << " s, " << (fit.trustworthy ? "trustworthy" : "NOT trustworthy")
            << ")\n";
  for (const auto& problem : fit.problems) std::cout << "  - " << problem << "\n";
}

// What the campaign will cost, before it runs: one run's set-up is built (at a point of the first
// phase drawn with the campaign's seed; material parameters change neither the particle count nor,
// much, the step), one snapshot of it is written to measure the disk per run, and its first
// `benchmark_steps` steps are timed here to measure the core-seconds per step.
void print_expected_cost(const CampaignConfig& config, std::ostream& out) {
  if (!config.run_template.contains("problem")) return;  // a template some other program runs
  constexpr int benchmark_steps = 20;
  try {
    const auto& space = config.phases.front().space;
    sampling::Rng rng(config.seed);
    std::vector<double> unit(space.dimension());
    sampling::draw_unit_point(space, rng, unit);
    const Eigen::VectorXd physical = space.to_physical(unit);
    const auto spec = make_run_spec(config, std::vector<double>(physical.data(), physical.data() + physical.size()));
    const auto estimate =
        solver::estimate_run(spec, config.file, config.base_dir, fs::temp_directory_path().string(), benchmark_steps);
    const auto kib = [](std::int64_t bytes) { return std::to_string((bytes + 1023) / 1024) + " KiB"; };
    out << "disk per run: " << estimate.snapshots << " snapshots x " << kib(estimate.snapshot_bytes) << " = "
        << kib(estimate.snapshot_bytes_total()) << " (" << estimate.particles << " particles; campaign/snapshots "
        << (config.snapshots.empty() ? "not set, the template's controls/snapshot_interval_s" : "\"" + config.snapshots + "\"")
        << "; checkpoints, up to controls/keep_checkpoints of about that size each, come on top)\n";
    if (estimate.benchmark_steps == 0) return;
    const CostPlan plan = cost_plan(config, estimate.core_seconds());
    char text[512];
    std::snprintf(text, sizeof text,
                  "expected cost: %d to %d runs x %.3g core-h = %.3g to %.3g core-h (one run: ~%.0f steps to %.3g s at "
                  "%.3g s per step on %d core(s), measured over its first %d steps here)\n",
                  plan.runs_min, plan.runs_max, plan.core_hours_per_run, plan.core_hours_min(), plan.core_hours_max(),
                  estimate.steps(), estimate.t_end_s, estimate.benchmark_wall_s / estimate.benchmark_steps,
                  estimate.benchmark_threads, estimate.benchmark_steps);
    out << text;
    const bool minutes = plan.wall_hours_max() < 1.5;
    const double per_hour = minutes ? 60.0 : 1.0;
    std::snprintf(text, sizeof text,
                  "  on the launcher's %d cores (%d per run, %d runs at a time): about %.3g to %.3g %s wall\n",
                  config.launcher.cores, plan.cores_per_run, plan.runs_at_a_time, plan.wall_hours_min() * per_hour,
                  plan.wall_hours_max() * per_hour, minutes ? "min" : "h");
    out << text;
  } catch (const std::exception& e) {
    out << "disk and cost per run: not estimated (" << e.what() << ")\n";
  }
}

}  // namespace

void add_campaign_commands(CLI::App& app) {
  CLI::App* group = campaign_group(app);

  struct NewArgs {
    std::string config, db;
  };
  auto new_args = std::make_shared<NewArgs>();
  auto* create = group->add_subcommand("new", "Validate a campaign config and store it in a new campaign database");
  create->add_option("config", new_args->config, "Run spec with a \"campaign\" section (JSON)")->required()->check(CLI::ExistingFile);
  create->add_option("--db", new_args->db, "Campaign database (SQLite; created when absent)")->required();
  create->callback([new_args] {
    reporting_errors([&] {
      const auto id = create_campaign(new_args->config, new_args->db);
      const auto config = load_campaign_config(new_args->config);
      int scans = 0;
      for (const auto& phase : config.phases) scans += phase.scans;
      std::cout << "created campaign '" << config.name << "' (id " << id << ") in " << new_args->db << ": "
                << config.phases.size() << " phases, " << scans << " scans, " << config.axis_names.size()
                << " axes; target dV " << config.target_delta_v_m_s << " +- " << config.tolerance_m_s
                << " m/s\n";
      print_expected_cost(config, std::cout);
      std::cout << "next: deflect campaign run --db " << new_args->db << "\n";
    });
  });

  struct RunArgs {
    std::string db, launcher, log = "auto";
    int cores = 0;
    double poll_interval_s = 0.0;
  };
  auto run_args = std::make_shared<RunArgs>();
  auto* run = group->add_subcommand("run", "Run or resume the campaign of a database (reconciles first)");
  run->add_option("--db", run_args->db, "Campaign database (SQLite)")->required()->check(CLI::ExistingFile);
  run->add_option("--launcher", run_args->launcher, "inprocess, local or slurm (default: the config's)")
      ->check(CLI::IsMember({"inprocess", "local", "slurm"}));
  run->add_option("--cores", run_args->cores, "Core budget of the local launcher (default: the config's)")
      ->check(CLI::Range(1, 1'000'000));
  run->add_option("--poll-interval", run_args->poll_interval_s, "Seconds between monitor passes (default: the config's)")
      ->check(CLI::Range(0.001, 3600.0));
  run->add_option("--log", run_args->log, "auto (live line on a terminal, JSON lines otherwise), live, json or quiet")
      ->check(CLI::IsMember({"auto", "live", "json", "quiet"}));
  run->callback([run_args] {
    reporting_errors([&] {
      RunOptions options;
      options.db_path = run_args->db;
      if (!run_args->launcher.empty()) options.launcher_kind = run_args->launcher;
      if (run_args->cores > 0) options.cores = run_args->cores;
      if (run_args->poll_interval_s > 0) options.poll_interval_s = run_args->poll_interval_s;
      options.log_style = run_args->log == "live"    ? LogStyle::live
                          : run_args->log == "json"  ? LogStyle::structured
                          : run_args->log == "quiet" ? LogStyle::quiet
                                                     : LogStyle::automatic;
      // SIGINT / SIGTERM end the loop cleanly; local and Slurm jobs keep running and are adopted
      // by the next `deflect campaign run`.
      solver::install_stop_signal_handlers();
      options.should_stop = [] { return solver::stop_signal_received(); };
      const auto summary = run_campaign(options);
      print_summary(std::cout, summary);
    });
  });

  struct ExtrapolateArgs {
    std::string history, quantity = "delta_v";
    bool json = false;
  };
  auto ex_args = std::make_shared<ExtrapolateArgs>();
  auto* extrapolate = app.add_subcommand("extrapolate", "Fit a run's dV(t) (or beta(t)) history and print its value at t -> inf");
  extrapolate->add_option("history", ex_args->history, "history.h5, its .csv sidecar, or a run folder")->required()->check(CLI::ExistingPath);
  extrapolate->add_option("--quantity", ex_args->quantity, "delta_v or beta")->check(CLI::IsMember({"delta_v", "beta"}));
  extrapolate->add_flag("--json", ex_args->json, "Print the fit as one JSON object");
  extrapolate->callback([ex_args] {
    reporting_errors([&] { extrapolate_command(ex_args->history, ex_args->quantity, ex_args->json); });
  });
  add_rerun_commands(app);
}

}  // namespace deflect::campaign
