#pragma once
// Watching a run's history and the early-stop rule.
//
// The rule is a pure function of the history: it is evaluated on the prefixes of k·check_every_rows
// rows (k = 1, 2, ...; at least min_rows rows reaching min_simulated_time_s) and fires at the first
// prefix whose extrapolation is trustworthy and whose interval ΔV∞ ± margin·σ lies entirely
// outside the target window. Because the verdict does not depend on when the campaign happened to
// look, a campaign that was interrupted (and so looked later) reaches the same verdicts, and the
// same ΔV∞ for stopped runs, as one that was not.
#include "deflect/campaign/config.hpp"
#include "deflect/db/records.hpp"

#include <nlohmann/json.hpp>

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace deflect::campaign {

/// The time series of one run as the campaign uses it (from history.h5.csv).
struct RunHistory {
  std::vector<double> time_s;
  std::vector<double> delta_v_m_s;
  std::vector<double> beta;            // empty when the history has no beta column
  std::vector<db::HistorySample> samples;  // every row, for the DB
  [[nodiscard]] std::size_t rows() const { return time_s.size(); }
};

/// Reads <run_dir>/history.h5.csv, the crash-safe sidecar (an unterminated last line is skipped).
/// Returns nullopt when there is no history yet; throws std::runtime_error when it is unreadable
/// or lacks the time and delta_v columns. Rows whose time does not increase are dropped (a row
/// repeated by a restart).
[[nodiscard]] std::optional<RunHistory> read_run_history(const std::filesystem::path& run_dir);

struct EarlyStopVerdict {
  std::size_t decision_rows = 0;     // length of the prefix that decided
  double decision_time_s = 0.0;      // its last simulated time
  double delta_v_inf_m_s = 0.0;      // the extrapolated ΔV∞ of that prefix
  double delta_v_inf_stderr_m_s = 0.0;
  nlohmann::json fit;                // extrapolate::to_json of the deciding fit
  [[nodiscard]] std::string describe(const CampaignConfig& config) const;
};

/// Evaluates the rule on the prefixes not yet evaluated: those longer than `evaluated_rows` and
/// no longer than history.rows(). Updates `evaluated_rows`; returns the first firing prefix.
[[nodiscard]] std::optional<EarlyStopVerdict> evaluate_early_stop(const RunHistory& history, const CampaignConfig& config,
                                                                  std::size_t& evaluated_rows);
/// The whole history from the start: the verdict a run gets whenever it is judged.
[[nodiscard]] std::optional<EarlyStopVerdict> early_stop_verdict(const RunHistory& history, const CampaignConfig& config);

}  // namespace deflect::campaign
