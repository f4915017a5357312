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
#include "deflect/extrapolate/history_fit.hpp"

#include <nlohmann/json.hpp>

#include <cstddef>
#include <filesystem>
#include <map>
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

/// What the campaign's own finished runs say about prefix fits: at a prefix of `rows` history rows,
/// the ratios q = (ΔV∞ of the whole history) / (ΔV∞ of the prefix's trustworthy fit).
struct PrefixRatio {
  std::size_t rows = 0;
  double ratio = 0.0;
};
/// The ratios of one finished run on the rule's prefix grid (k·check_every_rows ≥ min_rows rows);
/// empty when its own ΔV∞ is not trustworthy (`final_delta_v_inf` empty).
[[nodiscard]] std::vector<PrefixRatio> prefix_ratios(const RunHistory& history, std::optional<double> final_delta_v_inf,
                                                     const EarlyStopConfig& rule);

/// The band of ratios per prefix length over a set of finished runs (a deterministic function of
/// that set: the runs the run's scan learned from).
struct PrefixCalibration {
  struct Band {
    double low = 0.0, high = 0.0;  // widened min and max of the ratios
    int runs = 0;
  };
  std::map<std::size_t, Band> by_rows;
  int runs = 0;                    // finished runs with a trustworthy ΔV∞ that contributed
  [[nodiscard]] const Band* band(std::size_t rows, int min_runs) const;
};
[[nodiscard]] PrefixCalibration calibrate_prefixes(const std::vector<std::vector<PrefixRatio>>& runs,
                                                   const EarlyStopConfig& rule);

/// The time and ΔV columns of a history the store keeps (what the early-stop rule reads).
[[nodiscard]] RunHistory history_from_samples(const std::vector<db::HistorySample>& samples);

struct EarlyStopVerdict {
  std::size_t decision_rows = 0;     // length of the prefix that decided
  double decision_time_s = 0.0;      // its last simulated time
  double delta_v_inf_m_s = 0.0;      // the forecast ΔV∞: the prefix's, scaled by the band's middle when calibrated
  double delta_v_inf_stderr_m_s = 0.0;
  bool calibrated = false;           // decided by the calibrated band (else by the prefix's own ±margin·σ)
  double forecast_low_m_s = 0.0, forecast_high_m_s = 0.0;  // the interval that missed the window
  double prefix_delta_v_inf_m_s = 0.0;  // the prefix fit's own ΔV∞
  extrapolate::HistoryFit fit;       // the deciding prefix fit
  [[nodiscard]] std::string describe(const CampaignConfig& config) const;
};

/// Evaluates the rule on the prefixes not yet evaluated: those longer than `evaluated_rows` and
/// no longer than history.rows(). Updates `evaluated_rows`; returns the first firing prefix.
/// With a calibration, a prefix whose length has a band of ≥ calibration_min_runs runs is judged by
/// the band (ΔV∞ in [prefix ΔV∞ · low, prefix ΔV∞ · high], no min_simulated_time_s); any other
/// prefix by the prefix's own interval ±margin·σ, and only from min_simulated_time_s on.
[[nodiscard]] std::optional<EarlyStopVerdict> evaluate_early_stop(const RunHistory& history, const CampaignConfig& config,
                                                                  std::size_t& evaluated_rows,
                                                                  const PrefixCalibration* calibration = nullptr);
/// The whole history from the start: the verdict a run gets whenever it is judged.
[[nodiscard]] std::optional<EarlyStopVerdict> early_stop_verdict(const RunHistory& history, const CampaignConfig& config,
                                                                 const PrefixCalibration* calibration = nullptr);

}  // namespace deflect::campaign
