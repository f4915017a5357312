#pragma once
// The state machine behind run_campaign (campaign.hpp). One object per `deflect campaign run`:
// the loop, planning and submission live in campaign/src/scan/campaign.cpp; polling, monitoring,
// ingestion and the handling of lost runs (the reconciliation a resume starts with) in
// campaign/src/scan/reconcile.cpp.
#include "deflect/campaign/campaign.hpp"
#include "deflect/campaign/campaign_progress.hpp"
#include "deflect/campaign/monitor.hpp"
#include "deflect/campaign/outcome.hpp"
#include "deflect/db/store.hpp"

#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace deflect::campaign {

class CampaignRunner {
 public:
  explicit CampaignRunner(const RunOptions& options);
  CampaignSummary run();

 private:
  struct Watch {                       // what the monitor knows of one active run
    std::size_t evaluated_rows = 0;
    std::size_t stored_rows = 0;
    std::optional<EarlyStopVerdict> verdict;
    std::chrono::steady_clock::time_point stop_sent{};
    bool stop_requested = false;
    std::chrono::steady_clock::time_point last_history_write{};
  };

  // campaign.cpp
  enum class Planning { planned, waiting, exhausted };
  /// Plans the next search scan when the runs it learns from have settled (docs/campaign.md
  /// "Planning"): waiting when they have not, exhausted when no scan is left or the budget is spent.
  Planning plan_next_scan();
  void submit_pending();
  bool submit(const db::RunRecord& run, bool count_as_retry);  // false: the launcher is full
  [[nodiscard]] bool is_settled(const db::RunRecord& run) const;
  [[nodiscard]] bool retryable(const db::RunRecord& run) const;
  void report_progress();
  [[nodiscard]] std::filesystem::path run_dir_of(std::int64_t run_id) const;
  /// The run's judgement by the one success rule (outcome.hpp), cached until the run is ingested.
  [[nodiscard]] const RunJudgement& judgement_of(const db::RunRecord& run);
  /// Its best ΔV: what the surrogate learns from.
  [[nodiscard]] std::optional<double> outcome_of(const db::RunRecord& run) { return judgement_of(run).delta_v.value; }
  /// The early-stop calibration of a search run: from the finished runs of plan.hpp
  /// `runs_calibrating` (calibration nullptr for re-runs or when calibration is off; pending while
  /// one of those runs has not settled, and then the run gets no verdict yet).
  struct CalibrationLookup {
    const PrefixCalibration* calibration = nullptr;
    bool pending = false;
  };
  [[nodiscard]] CalibrationLookup calibration_for(const db::RunRecord& run);
  /// The scans the search planned (re-run scans, kind "rerun", left out).
  [[nodiscard]] std::vector<db::ScanRecord> search_scans() const;
  /// The config a run's spec is made from: the campaign's, or its re-run phase's (overrides applied).
  [[nodiscard]] const CampaignConfig& config_for(const db::RunRecord& run);

  // reconcile.cpp
  void poll_active();
  void settle_ended(const db::RunRecord& run, const JobRecord& job, const JobStatus& status);
  void ingest(const db::RunRecord& run, const nlohmann::json& result);
  void handle_lost(const db::RunRecord& run, const std::string& why, bool restart_allowed);
  void monitor(const db::RunRecord& run, const JobRecord& job);
  Launcher& launcher_for(const std::string& kind);
  [[nodiscard]] JobRecord job_record_of(const db::RunRecord& run) const;
  [[nodiscard]] static db::JobInfo job_info_of(const JobRecord& job);
  [[nodiscard]] double t_end_s() const;

  RunOptions options_;
  db::Store store_;
  db::CampaignRecord campaign_;
  CampaignConfig config_;
  std::filesystem::path runs_dir_;
  std::unique_ptr<Launcher> launcher_;
  std::map<std::string, std::unique_ptr<Launcher>> other_launchers_;
  std::map<std::int64_t, Watch> watches_;
  std::map<std::int64_t, std::int64_t> phase_ids_;  // phase index → phase id
  std::map<std::int64_t, CampaignConfig> rerun_configs_;  // re-run scan id → its phase's config
  // ΔV∞ the surrogate learns from each settled run (final rows are immutable, so this never goes stale).
  std::map<std::int64_t, RunJudgement> outcomes_;
  std::map<std::int64_t, PrefixCalibration> calibrations_;                    // by judged run id
  std::map<std::int64_t, std::optional<CalibrationRun>> calibration_runs_;  // by finished run id
  [[nodiscard]] int overlap_of_phase_id(std::int64_t phase_id) const;  // overlap_runs_, 0 for edge steps
  int overlap_runs_ = 0;  // runs of the previous scan a scan does not wait for (docs/campaign.md "Planning")
  std::set<std::int64_t> lost_waiting_;              // lost runs waiting for a free launcher slot
  std::unique_ptr<ProgressReporter> progress_;
  CampaignSummary summary_;
  bool first_pass_ = true;
  int max_active_ = 1;
  std::chrono::steady_clock::time_point last_heartbeat_{};
};

}  // namespace deflect::campaign
