// The calibrated early stop (campaign/monitor.hpp): prefix ratios of finished runs, the band they
// make, and verdicts judged by it. Histories are ΔV(t) = A (1 − e^(−t/τ)) with a fixed ±2e-5 m/s
// wiggle, 50 rows of 0.02 s (the model solver's shape); the window is −0.026 ± 0.001 m/s.
#include "deflect/campaign/config.hpp"
#include "deflect/campaign/monitor.hpp"

#include "campaign_test_support.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>

using namespace deflect::campaign;

namespace {

RunHistory exponential_history(double asymptote_m_s, double tau_s = 0.1, std::size_t rows = 50) {
  RunHistory h;
  for (std::size_t k = 1; k <= rows; ++k) {
    const double t = 0.02 * static_cast<double>(k);
    h.time_s.push_back(t);
    h.delta_v_m_s.push_back(asymptote_m_s * (1.0 - std::exp(-t / tau_s)) + 2e-5 * std::sin(7.3 * static_cast<double>(k)));
  }
  return h;
}

CampaignConfig window_config() {
  auto doc = deflect::test::model_campaign_document("/bin/true");
  doc["campaign"]["target"] = {{"delta_v_m_s", -0.026}, {"tolerance_m_s", 0.001}};
  auto config = campaign_config_from_json(doc, "test.json");
  config.early_stop.min_simulated_time_s = 0.8;  // the sigma rule waits; a calibrated band need not
  return config;
}

// A band as if finished runs had ended at `low`–`high` times their prefix ΔV∞, at every prefix.
PrefixCalibration band(double low, double high, const CampaignConfig& config, int runs = 10) {
  std::vector<std::vector<PrefixRatio>> per_run;
  for (int r = 0; r < runs; ++r) {
    std::vector<PrefixRatio> ratios;
    const double ratio = low + (high - low) * r / (runs - 1);
    for (std::size_t rows = 10; rows < 50; rows += 5) ratios.push_back({rows, ratio});
    per_run.push_back(ratios);
  }
  auto rule = config.early_stop;
  rule.calibration_widening = 0.0;
  return calibrate_prefixes(per_run, rule);
}

}  // namespace

TEST_CASE("early stop calibration: a finished run's prefix ratios, its band, and the widening", "[early_stop]") {
  const auto config = window_config();
  const auto history = exponential_history(-0.02);
  const auto ratios = prefix_ratios(history, -0.02, config.early_stop);
  REQUIRE(ratios.size() >= 5);
  double worst = 0.0;
  for (const auto& r : ratios) {
    CHECK(r.rows % static_cast<std::size_t>(config.early_stop.check_every_rows) == 0);
    CHECK(r.rows >= static_cast<std::size_t>(config.early_stop.min_rows));
    CHECK(r.rows < history.rows());
    worst = std::max(worst, std::abs(r.ratio - 1.0));
  }
  std::cout << "exponential history: " << ratios.size() << " prefix ratios, largest |ratio - 1| " << worst << "\n";
  CHECK(worst < 0.05);  // a model the fit can represent: prefixes already find its asymptote
  CHECK(prefix_ratios(history, std::nullopt, config.early_stop).empty());  // untrustworthy final: no lesson

  auto rule = config.early_stop;
  rule.calibration_widening = 0.5;
  const auto calibration = calibrate_prefixes({{{10, 1.2}, {15, 1.1}}, {{10, 1.4}}, {}}, rule);
  CHECK(calibration.runs == 2);
  REQUIRE(calibration.by_rows.count(10));
  CHECK(calibration.by_rows.at(10).low == Approx(1.1));   // 1.2 − 0.5 × 0.2
  CHECK(calibration.by_rows.at(10).high == Approx(1.5));  // 1.4 + 0.5 × 0.2
  CHECK(calibration.by_rows.at(10).runs == 2);
  CHECK(calibration.band(10, 2) != nullptr);
  CHECK(calibration.band(10, 3) == nullptr);
  CHECK(calibration.band(15, 2) == nullptr);  // one run only
}

TEST_CASE("early stop calibration: the band saves a run the prefix sigma would stop, and stops a miss sooner",
          "[early_stop]") {
  const auto config = window_config();
  // The campaign's runs ended 1.25–1.35 × their prefix ΔV∞ (ΔV(t) that still grows after the prefix).
  const auto calibration = band(1.25, 1.35, config);

  // A run 0.9 s into its 1 s, whose prefix ΔV∞ is −0.020 m/s: alone (±3σ) far outside −0.026 ± 0.001
  // and stopped at 0.8 s; by the band, ΔV∞ ∈ [−0.027, −0.025]: it may hit, so it goes on. (At t_end
  // the whole history is no prefix: its own ΔV∞ is the run's answer, ratio 1 by definition.)
  const auto would_hit = exponential_history(-0.020, 0.1, 45);
  const auto by_sigma = early_stop_verdict(would_hit, config, nullptr);
  REQUIRE(by_sigma);
  CHECK_FALSE(by_sigma->calibrated);
  CHECK(by_sigma->decision_time_s >= 0.8 - 1e-12);
  const auto kept = early_stop_verdict(would_hit, config, &calibration);
  if (kept) std::cout << "unexpected: " << kept->describe(config) << "\n";
  CHECK_FALSE(kept);

  // A prefix ΔV∞ of −0.012 m/s: ΔV∞ ∈ [−0.0162, −0.015], a miss, stopped at the first prefix the
  // band covers (10 rows, 0.2 s) instead of waiting for min_simulated_time_s.
  const auto misses = exponential_history(-0.012);
  const auto calibrated = early_stop_verdict(misses, config, &calibration);
  REQUIRE(calibrated);
  CHECK(calibrated->calibrated);
  CHECK(calibrated->decision_rows == 10);
  CHECK(calibrated->forecast_low_m_s > config.window_high());  // entirely above the window
  CHECK(calibrated->delta_v_inf_m_s == Approx(-0.012 * 1.30).epsilon(0.03));            // the band's middle
  std::cout << "calibrated verdict: " << calibrated->describe(config) << "\n";

  // The verdict is a function of the history, not of how it was read: row by row gives the same.
  RunHistory growing;
  std::size_t evaluated = 0;
  std::optional<EarlyStopVerdict> incremental;
  for (std::size_t k = 0; k < misses.rows() && !incremental; ++k) {
    growing.time_s.push_back(misses.time_s[k]);
    growing.delta_v_m_s.push_back(misses.delta_v_m_s[k]);
    incremental = evaluate_early_stop(growing, config, evaluated, &calibration);
  }
  REQUIRE(incremental);
  CHECK(incremental->decision_rows == calibrated->decision_rows);
  CHECK(incremental->delta_v_inf_m_s == calibrated->delta_v_inf_m_s);

  // Too few calibrating runs at a prefix: the sigma rule decides there (and waits for its time).
  const auto thin = band(1.25, 1.35, config, 3);
  const auto fallback = early_stop_verdict(misses, config, &thin);
  REQUIRE(fallback);
  CHECK_FALSE(fallback->calibrated);
  CHECK(fallback->decision_time_s >= 0.8 - 1e-12);
}
