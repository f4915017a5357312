// The one success rule (deflect/campaign/outcome.hpp).
#include "deflect/campaign/outcome.hpp"

#include <cmath>

namespace deflect::campaign {

namespace {

bool finite(const std::optional<double>& x) { return x && std::isfinite(*x); }

BestValue best_of(const std::optional<double>& extrapolated, const std::optional<double>& extrapolated_stderr,
                  const std::optional<db::FitRecord>& fit, const std::optional<double>& at_end) {
  BestValue best;
  if (fit && fit->trustworthy && finite(extrapolated)) {
    best.value = extrapolated;
    best.stderr_of = extrapolated_stderr;
    best.basis = DeltaVBasis::extrapolated;
  } else if (finite(at_end)) {
    best.value = at_end;
    best.basis = DeltaVBasis::end_of_run;
  }
  return best;
}

}  // namespace

const char* to_string(DeltaVBasis basis) {
  switch (basis) {
    case DeltaVBasis::extrapolated: return "extrapolated";
    case DeltaVBasis::end_of_run: return "end_of_run";
    case DeltaVBasis::none: return "none";
  }
  return "none";
}

const char* to_string(Verdict verdict) {
  switch (verdict) {
    case Verdict::success: return "success";
    case Verdict::undecided: return "undecided";
    case Verdict::miss: return "miss";
    case Verdict::not_judged: return "not_judged";
  }
  return "not_judged";
}

BestValue best_delta_v(const std::optional<db::MetricsRecord>& metrics, const std::optional<db::FitRecord>& delta_v_fit) {
  if (!metrics) return {};
  return best_of(metrics->delta_v_inf_m_s, metrics->delta_v_inf_stderr_m_s, delta_v_fit, metrics->delta_v_m_s);
}

BestValue best_beta(const std::optional<db::MetricsRecord>& metrics, const std::optional<db::FitRecord>& beta_fit) {
  if (!metrics) return {};
  return best_of(metrics->beta_inf, metrics->beta_inf_stderr, beta_fit, metrics->beta);
}

bool in_target_window(double target_m_s, double tolerance_m_s, double delta_v_m_s) {
  return std::abs(delta_v_m_s - target_m_s) <= tolerance_m_s;
}

bool in_target_window(const db::CampaignRecord& campaign, std::optional<double> delta_v_m_s) {
  if (!finite(delta_v_m_s) || !campaign.target_delta_v_m_s || !campaign.target_tolerance_m_s) return false;
  return in_target_window(*campaign.target_delta_v_m_s, *campaign.target_tolerance_m_s, *delta_v_m_s);
}

Verdict judge_run(const db::CampaignRecord& campaign, db::RunState state, const BestValue& delta_v) {
  if (state != db::RunState::finished || !campaign.target_delta_v_m_s || !campaign.target_tolerance_m_s)
    return Verdict::not_judged;
  if (delta_v.basis != DeltaVBasis::extrapolated) return Verdict::undecided;
  return in_target_window(campaign, delta_v.value) ? Verdict::success : Verdict::miss;
}

RunJudgement judge_run(const db::CampaignRecord& campaign, const db::RunRecord& run,
                       const std::optional<db::MetricsRecord>& metrics, const std::optional<db::FitRecord>& delta_v_fit,
                       const std::optional<db::FitRecord>& beta_fit) {
  RunJudgement j;
  j.delta_v = best_delta_v(metrics, delta_v_fit);
  j.beta = best_beta(metrics, beta_fit);
  j.verdict = judge_run(campaign, run.state, j.delta_v);
  return j;
}

}  // namespace deflect::campaign
