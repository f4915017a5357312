#pragma once
// The campaign: `deflect campaign new` stores a validated config in a database; `deflect campaign
// run` reconciles the database with the world (ingests results, restarts lost runs, resubmits,
// retries) and then runs the scan loop until every phase's scans are done (docs/campaign.md).
#include "deflect/campaign/config.hpp"
#include "deflect/campaign/launcher.hpp"

#include <atomic>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>

namespace deflect::campaign {

/// Validates the config file and stores it (with its phases) in the database at db_path, which is
/// created when absent. Throws solver::ConfigError for a bad config, std::runtime_error when the
/// database already holds a campaign of that name or the runs folder already holds runs.
/// Returns the campaign id.
std::int64_t create_campaign(const std::string& config_path, const std::string& db_path);

enum class LogStyle { automatic, live, structured, quiet };

struct RunOptions {
  std::string db_path;
  std::optional<std::string> launcher_kind;  // overrides the config's launcher kind
  std::optional<int> cores;                  // overrides the config's core budget
  std::optional<double> poll_interval_s;     // overrides the config's poll interval [s]
  /// Tests: a launcher to use instead of the configured one (e.g. in-process with a model solver).
  std::function<std::unique_ptr<Launcher>(const CampaignConfig&)> make_launcher;
  LogStyle log_style = LogStyle::automatic;  // automatic: live line on a TTY, JSON lines otherwise
  std::ostream* log = nullptr;               // default std::cerr
  /// Polled every pass; true ends the loop, leaving local/Slurm jobs running (a later `campaign
  /// run` adopts them) and stopping in-process jobs at a checkpoint.
  std::function<bool()> should_stop;
  /// Ends the loop after this many passes (tests; 0: no limit).
  long max_passes = 0;
};

struct CampaignSummary {
  bool complete = false;        // every scan planned and every run settled
  int scans = 0;
  int runs = 0;
  int finished = 0;
  int stopped_early = 0;
  int failed = 0;
  int active = 0;               // still submitted or running when the loop ended
  int reruns = 0;               // runs of re-run phases (counted in runs and the states too)
  int successes = 0;            // search runs successful by the one rule (outcome.hpp)
  int undecided = 0;            // finished search runs whose ΔV∞ is not trustworthy
  double simulated_time_saved_s = 0.0;  // Σ (t_end − t_stopped) over runs stopped early
  double wall_time_s = 0.0;
  // What the first reconciliation did (resume).
  int reconciled_ingested = 0;
  int reconciled_adopted = 0;
  int reconciled_retried = 0;
};

/// Runs (or resumes) the campaign of the database. Takes the database's writer lock.
CampaignSummary run_campaign(const RunOptions& options);

/// Printed at the end of `deflect campaign run`.
void print_summary(std::ostream& out, const CampaignSummary& summary);

}  // namespace deflect::campaign

namespace CLI {
class App;
}

namespace deflect::campaign {
/// Registers `campaign new`, `campaign run` (under the shared `campaign` command) and `extrapolate`.
void add_campaign_commands(CLI::App& app);

}  // namespace deflect::campaign
