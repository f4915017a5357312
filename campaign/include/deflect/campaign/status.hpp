#pragma once
// `deflect campaign status`: per scan, how many runs are planned, submitted, running, finished,
// stopped early and failed, how many succeeded, and when the rest should be done.
#include "deflect/campaign/query.hpp"
#include "deflect/db/store.hpp"

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace deflect::campaign {

struct StateCounts {
  int planned = 0;
  int submitted = 0;
  int running = 0;
  int finished = 0;
  int stopped_early = 0;
  int failed = 0;
  int successes = 0;  ///< the one success rule (outcome.hpp): finished, trustworthy ΔV∞ in the window
  int undecided = 0;  ///< finished runs whose ΔV∞ is not trustworthy
  [[nodiscard]] int total() const { return planned + submitted + running + finished + stopped_early + failed; }
  [[nodiscard]] int open() const { return planned + submitted + running; }
  void add(const QueryRow& row);
};

struct ScanStatus {
  int index = 0;
  std::string phase;
  std::string kind;
  StateCounts counts;
  std::optional<double> eta_s;  ///< until its open runs end; empty when nothing is left or unknown
};

struct CampaignStatus {
  std::string campaign;
  std::optional<double> target_delta_v_m_s;
  std::optional<double> target_tolerance_m_s;
  std::vector<ScanStatus> scans;
  StateCounts totals;
  int budget_runs = 0;                   ///< sum of the phases' planned runs (0: unknown)
  std::optional<double> mean_run_wall_s; ///< over ended runs with a known wall time
  std::optional<double> eta_s;           ///< open runs plus the unplanned rest of the budget
  /// Measured cost: wall time × cores per run (the launcher's ranks_per_run × threads_per_rank)
  /// summed over the ended runs with a known wall time, and the budget at that rate.
  int cores_per_run = 1;
  int measured_runs = 0;
  double measured_core_h = 0.0;
  std::optional<double> expected_core_h;  ///< budget_runs × the measured core-h per run
  std::optional<db::WriterLockInfo> writer;  ///< the campaign process, if one holds the lock
  double now_unix_s = 0.0;
};

/// ETAs assume the runs still to come take the mean wall time of the ended ones and run as many
/// at a time as run now (at least one).
[[nodiscard]] CampaignStatus campaign_status(const db::Store& store, const std::string& campaign_name = "");

void write_status(std::ostream& out, const CampaignStatus& status, OutputFormat format);

/// Registers `campaign status` under the app's "campaign" subcommand, creating it if absent
/// (called by add_query_commands).
void add_status_commands(CLI::App& app);

}  // namespace deflect::campaign
