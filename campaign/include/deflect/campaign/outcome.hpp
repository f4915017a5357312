#pragma once
// The one success rule (docs/campaign.md "Success"): which ΔV a run stands for, and whether that ΔV
// lies in the campaign's target window. The scan loop (its events, progress line and summary), the
// surrogate's training values, `campaign status`, `query --successful`, `report`, `analyze` and
// `demo` all read it from here, so they count the same runs.
//
//   best ΔV   the run's trustworthy ΔV∞ (the fit of its whole history passed every check), else the
//             ΔV at the end of the run (basis "end_of_run"), else none;
//   success   a finished search run (not stopped early, not failed) whose best ΔV is a trustworthy
//             ΔV∞ inside target ± tolerance. A finished run whose ΔV∞ is not trustworthy is never a
//             success: ΔV(t) still grows at the end of a run, so an end value inside the window says
//             little about ΔV∞ (in either direction). Such a run is "undecided", counted and listed
//             apart, so a user sees how many runs the extrapolation could not settle.
#include "deflect/db/records.hpp"

#include <optional>
#include <string>

namespace deflect::campaign {

enum class DeltaVBasis { extrapolated, end_of_run, none };
[[nodiscard]] const char* to_string(DeltaVBasis basis);

struct BestValue {
  std::optional<double> value;      // [m/s] for ΔV, [1] for β
  std::optional<double> stderr_of;  // of an extrapolated value
  DeltaVBasis basis = DeltaVBasis::none;
};

/// The best ΔV of a run from its metrics and its delta_v fit (either may be absent).
[[nodiscard]] BestValue best_delta_v(const std::optional<db::MetricsRecord>& metrics,
                                     const std::optional<db::FitRecord>& delta_v_fit);
/// The same rule for β (beta_inf of a trustworthy beta fit, else β at the end).
[[nodiscard]] BestValue best_beta(const std::optional<db::MetricsRecord>& metrics, const std::optional<db::FitRecord>& beta_fit);

/// Inclusive: |ΔV − target| ≤ tolerance. False without a value or without a window.
[[nodiscard]] bool in_target_window(const db::CampaignRecord& campaign, std::optional<double> delta_v_m_s);
[[nodiscard]] bool in_target_window(double target_m_s, double tolerance_m_s, double delta_v_m_s);

enum class Verdict { success, undecided, miss, not_judged };
[[nodiscard]] const char* to_string(Verdict verdict);

/// For a finished run: success (trustworthy ΔV∞ in the window), miss (trustworthy ΔV∞ outside),
/// undecided (no trustworthy ΔV∞); not_judged for every other state (and for runs of
/// a campaign without a target window). Re-runs are judged by the same rule; callers that count the
/// search's successes leave them out (RunRecord::rerun_of).
[[nodiscard]] Verdict judge_run(const db::CampaignRecord& campaign, db::RunState state, const BestValue& delta_v);

/// What a stored run stands for, read from the store's records.
struct RunJudgement {
  BestValue delta_v, beta;
  Verdict verdict = Verdict::not_judged;
  [[nodiscard]] bool success() const { return verdict == Verdict::success; }
};
[[nodiscard]] RunJudgement judge_run(const db::CampaignRecord& campaign, const db::RunRecord& run,
                                     const std::optional<db::MetricsRecord>& metrics,
                                     const std::optional<db::FitRecord>& delta_v_fit,
                                     const std::optional<db::FitRecord>& beta_fit);

}  // namespace deflect::campaign
