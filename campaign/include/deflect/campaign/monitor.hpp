#pragma once
// Watching a run's history and the early-stop rule.
//
// The rule is a pure function of the history and of the finished runs it learns from: it is
// evaluated on the prefixes of k·check_every_rows rows (k = 1, 2, ...; at least min_rows rows) and
// fires at the first prefix whose forecast interval of ΔV∞ lies entirely outside the target
// window: the calibrated forecast from the prefix's shape where enough finished runs teach it, else
// the prefix fit's own ΔV∞ ± margin·σ from min_simulated_time_s on. Because the verdict does not
// depend on when the campaign happened to look, a campaign that was interrupted (and so looked
// later) reaches the same verdicts, and the same ΔV∞ for stopped runs, as one that was not.
#include "deflect/campaign/config.hpp"
#include "deflect/db/records.hpp"
#include "deflect/extrapolate/history_fit.hpp"

#include <nlohmann/json.hpp>

#include <array>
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

/// What a history prefix says about its final ΔV∞ without any fit (a function of its rows only):
/// where ΔV stands at the prefix's last time t and how fast it still grows,
///   x = (1, ln|ΔV(t)|, ln|ΔV(t)/ΔV(3t/4)|, ln|ΔV(t)/ΔV(t/2)|, ln|ΔV(t)/ΔV(t/4)|),
/// ΔV at earlier times interpolated linearly between rows.
inline constexpr std::size_t kPrefixFeatures = 5;
struct PrefixShape {
  std::size_t rows = 0;
  double sign = 0.0;  // of ΔV(t): the forecast keeps it
  std::array<double, kPrefixFeatures> features{};
};
/// nullopt when ΔV is zero (or not finite) at one of the four times: a prefix that says nothing yet.
[[nodiscard]] std::optional<PrefixShape> prefix_shape(const RunHistory& history, std::size_t rows);

/// A finished run as a lesson for the early stop: its prefix shapes on the rule's grid
/// (k·check_every_rows ≥ min_rows rows, shorter than the whole history) and its final ΔV∞.
struct CalibrationRun {
  std::vector<PrefixShape> prefixes;
  double final_delta_v_inf_m_s = 0.0;
};
/// nullopt when the run's own ΔV∞ is not trustworthy (`final_delta_v_inf` empty or not finite).
[[nodiscard]] std::optional<CalibrationRun> calibration_run(const RunHistory& history, std::optional<double> final_delta_v_inf,
                                                            const EarlyStopConfig& rule);

/// Per prefix length, a least-squares forecast ln|ΔV∞| ≈ w·x over a set of finished runs (the runs
/// the judged run learns from, plan.hpp `runs_calibrating`), and its error band: the smallest and
/// largest leave-one-out residual (each run forecast by the model of the others), widened by
/// calibration_widening × their spread on each side. A deterministic function of that set. A model
/// judges only prefixes inside the span of its runs (leverage ≤ the largest of theirs).
struct PrefixCalibration {
  struct Model {
    std::array<double, kPrefixFeatures> weights{};
    double residual_low = 0.0, residual_high = 0.0;  // [1] of ln|ΔV∞|, widened
    int runs = 0;
    // Where the forecast may be trusted: a prefix whose leverage x (XᵀX)⁻¹ xᵀ exceeds the largest of
    // the teaching runs' lies outside what they span, and a linear forecast there is an extrapolation.
    std::array<double, kPrefixFeatures * kPrefixFeatures> inverse_normal{};  // (XᵀX + λ)⁻¹, row-major
    double max_leverage = 0.0;
    [[nodiscard]] double leverage(const std::array<double, kPrefixFeatures>& x) const;
  };
  std::map<std::size_t, Model> by_rows;
  int runs = 0;  // finished runs with a trustworthy ΔV∞ that contributed
  [[nodiscard]] const Model* model(std::size_t rows, int min_runs) const;
};
[[nodiscard]] PrefixCalibration calibrate_prefixes(const std::vector<CalibrationRun>& runs, const EarlyStopConfig& rule);

/// The time and ΔV columns of a history the store keeps (what the early-stop rule reads).
[[nodiscard]] RunHistory history_from_samples(const std::vector<db::HistorySample>& samples);

struct EarlyStopVerdict {
  std::size_t decision_rows = 0;     // length of the prefix that decided
  double decision_time_s = 0.0;      // its last simulated time
  double delta_v_inf_m_s = 0.0;      // the forecast ΔV∞: the calibrated forecast's middle, else the prefix fit's
  double delta_v_inf_stderr_m_s = 0.0;
  bool calibrated = false;           // decided by the calibrated forecast (else by the prefix fit's own ±margin·σ)
  double forecast_low_m_s = 0.0, forecast_high_m_s = 0.0;  // the interval that missed the window
  double prefix_delta_v_inf_m_s = 0.0;  // the prefix fit's own ΔV∞ (what the σ rule would have used)
  extrapolate::HistoryFit fit;       // the fit of the deciding prefix (stored with a stopped run)
  [[nodiscard]] std::string describe(const CampaignConfig& config) const;
};

/// Evaluates the rule on the prefixes not yet evaluated: those longer than `evaluated_rows` and
/// no longer than history.rows(). Updates `evaluated_rows`; returns the first firing prefix.
/// With a calibration, a prefix whose length has a model of ≥ calibration_min_runs runs is judged by
/// it (ΔV∞ in sign · exp(w·x + [residual_low, residual_high]), no min_simulated_time_s); any other
/// prefix by its trustworthy fit's own interval ±margin·σ, and only from min_simulated_time_s on.
[[nodiscard]] std::optional<EarlyStopVerdict> evaluate_early_stop(const RunHistory& history, const CampaignConfig& config,
                                                                  std::size_t& evaluated_rows,
                                                                  const PrefixCalibration* calibration = nullptr);
/// The whole history from the start: the verdict a run gets whenever it is judged.
[[nodiscard]] std::optional<EarlyStopVerdict> early_stop_verdict(const RunHistory& history, const CampaignConfig& config,
                                                                 const PrefixCalibration* calibration = nullptr);

}  // namespace deflect::campaign
