// The calibrated early stop (campaign/monitor.hpp): the shape of a prefix, the forecast of ΔV∞ a
// set of finished runs teaches, its leave-one-out band, the verdicts it gives, and which runs teach
// which (plan.hpp runs_calibrating). Histories are ΔV(t) = A (1 − e^(−t/τ)), 50 rows of 0.02 s (the
// model solver's shape); the window is −0.026 ± 0.001 m/s.
#include "deflect/campaign/config.hpp"
#include "deflect/campaign/monitor.hpp"
#include "deflect/campaign/plan.hpp"

#include "campaign_test_support.hpp"

#include <Eigen/Dense>
#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>
#include <span>

using namespace deflect::campaign;

namespace {

RunHistory exponential_history(double asymptote_m_s, double tau_s = 0.1, std::size_t rows = 50, double wiggle_m_s = 0.0,
                               double slow_share = 0.0) {
  RunHistory h;
  for (std::size_t k = 1; k <= rows; ++k) {
    const double t = 0.02 * static_cast<double>(k);
    // with slow_share, a part of ΔV grows on 4τ: what real histories do after the first rise
    const double rise = (1.0 - slow_share) * (1.0 - std::exp(-t / tau_s)) + slow_share * (1.0 - std::exp(-t / (4.0 * tau_s)));
    h.time_s.push_back(t);
    h.delta_v_m_s.push_back(asymptote_m_s * rise + wiggle_m_s * std::sin(7.3 * static_cast<double>(k)));
  }
  return h;
}

CampaignConfig window_config() {
  auto doc = deflect::test::model_campaign_document("/bin/true");
  doc["campaign"]["target"] = {{"delta_v_m_s", -0.026}, {"tolerance_m_s", 0.001}};
  auto config = campaign_config_from_json(doc, "test.json");
  config.early_stop.min_simulated_time_s = 0.8;  // the sigma rule waits; a calibrated forecast need not
  return config;
}

// Finished runs of a family: asymptotes spread over [a_low, a_high], time scales over [tau_low, tau_high].
std::vector<CalibrationRun> family(const CampaignConfig& config, int runs, double a_low, double a_high, double tau_low,
                                   double tau_high, double wiggle_m_s = 0.0, double slow_share = 0.0) {
  std::vector<CalibrationRun> out;
  for (int r = 0; r < runs; ++r) {
    const double u = static_cast<double>(r) / (runs - 1);
    const double v = std::fmod(0.618034 * r, 1.0);  // a second coordinate, not aligned with the first
    const double a = a_low + (a_high - a_low) * u, tau = tau_low + (tau_high - tau_low) * v;
    // the run's own ΔV∞: what its full history extrapolates to (here the model's asymptote)
    if (auto run = calibration_run(exponential_history(a, tau, 50, wiggle_m_s, slow_share), a, config.early_stop))
      out.push_back(*run);
  }
  return out;
}

// 16 finished runs with asymptotes −0.010 … −0.045 m/s, time scales 0.08 … 0.16 s, and 40 % of ΔV
// rising on 4τ, so that ΔV at t_end is still short of ΔV∞ (the shape of the demo's histories).
constexpr double kSlowShare = 0.4;
PrefixCalibration still_rising_calibration(const CampaignConfig& config) {
  return calibrate_prefixes(family(config, 16, -0.010, -0.045, 0.08, 0.16, 2e-5, kSlowShare), config.early_stop);
}

// The rule gives no verdict (and says which one it would have given).
void check_kept(const std::optional<EarlyStopVerdict>& verdict, const CampaignConfig& config) {
  if (verdict) std::cout << "unexpected: " << verdict->describe(config) << "\n";
  CHECK_FALSE(verdict);
}

}  // namespace

TEST_CASE("early stop calibration: a prefix's shape features, by hand", "[early_stop]") {
  RunHistory linear;  // ΔV = −0.01 t: at t the features are ln(0.01 t), ln(4/3), ln 2, ln 4
  for (int k = 1; k <= 20; ++k) {
    linear.time_s.push_back(0.1 * k);
    linear.delta_v_m_s.push_back(-0.01 * 0.1 * k);
  }
  const auto shape = prefix_shape(linear, 20);
  REQUIRE(shape);
  CHECK(shape->rows == 20);
  CHECK(shape->sign == -1.0);
  CHECK(shape->features[0] == 1.0);
  CHECK(shape->features[1] == Approx(std::log(0.01 * 2.0)).epsilon(1e-12));
  CHECK(shape->features[2] == Approx(std::log(4.0 / 3.0)).epsilon(1e-12));
  CHECK(shape->features[3] == Approx(std::log(2.0)).epsilon(1e-12));
  CHECK(shape->features[4] == Approx(std::log(4.0)).epsilon(1e-12));
  // a quarter of the way in, ΔV was still zero: the prefix tells no growth rate yet
  RunHistory late = linear;
  for (std::size_t k = 0; k < 6; ++k) late.delta_v_m_s[k] = 0.0;
  CHECK_FALSE(prefix_shape(late, 20));

  const auto config = window_config();
  const auto lesson = calibration_run(exponential_history(-0.02), -0.02, config.early_stop);
  REQUIRE(lesson);
  for (const auto& p : lesson->prefixes) {
    CHECK(p.rows % static_cast<std::size_t>(config.early_stop.check_every_rows) == 0);
    CHECK(p.rows >= static_cast<std::size_t>(config.early_stop.min_rows));
    CHECK(p.rows < 50);  // the whole history teaches nothing
  }
  CHECK_FALSE(calibration_run(exponential_history(-0.02), std::nullopt, config.early_stop));  // untrustworthy final
}

TEST_CASE("early stop calibration: leave-one-out residuals equal refits without each run (reference)", "[early_stop]") {
  auto config = window_config();
  config.early_stop.calibration_widening = 0.0;
  const auto runs = family(config, 14, -0.012, -0.04, 0.08, 0.16, 2e-5);
  const auto calibration = calibrate_prefixes(runs, config.early_stop);
  CHECK(calibration.runs == 14);
  REQUIRE(calibration.by_rows.size() >= 5);
  double worst = 0.0;
  for (const auto& [rows, model] : calibration.by_rows) {
    // the same regression, solved again for every run left out, by a plain dense solve
    Eigen::MatrixXd x(14, static_cast<Eigen::Index>(kPrefixFeatures));
    Eigen::VectorXd y(14);
    Eigen::Index n = 0;
    for (const auto& run : runs)
      for (const auto& p : run.prefixes)
        if (p.rows == rows) {
          for (std::size_t k = 0; k < kPrefixFeatures; ++k) x(n, static_cast<Eigen::Index>(k)) = p.features[k];
          y(n++) = std::log(std::abs(run.final_delta_v_inf_m_s));
        }
    REQUIRE(n == 14);
    const double ridge = 1e-8 * (x.transpose() * x).trace() / static_cast<double>(kPrefixFeatures);
    double low = 1e300, high = -1e300;
    for (Eigen::Index out = 0; out < n; ++out) {
      Eigen::MatrixXd xo(n - 1, x.cols());
      Eigen::VectorXd yo(n - 1);
      for (Eigen::Index i = 0, j = 0; i < n; ++i)
        if (i != out) xo.row(j) = x.row(i), yo(j++) = y(i);
      Eigen::MatrixXd normal = xo.transpose() * xo;
      normal.diagonal().array() += ridge;
      const Eigen::VectorXd w = normal.fullPivLu().solve(xo.transpose() * yo);
      const double residual = y(out) - x.row(out).dot(w);
      low = std::min(low, residual), high = std::max(high, residual);
    }
    worst = std::max({worst, std::abs(low - model.residual_low), std::abs(high - model.residual_high)});
    CHECK(model.runs == 14);
  }
  std::cout << "leave-one-out band against refits: largest difference " << worst << " (of ln|dV_inf|)\n";
  CHECK(worst < 1e-9);

  // the widening, by hand: the band grows by widening × its spread on each side
  auto wide = config.early_stop;
  wide.calibration_widening = 0.5;
  const auto widened = calibrate_prefixes(runs, wide);
  for (const auto& [rows, model] : calibration.by_rows) {
    const double spread = model.residual_high - model.residual_low;
    CHECK(widened.by_rows.at(rows).residual_low == Approx(model.residual_low - 0.5 * spread));
    CHECK(widened.by_rows.at(rows).residual_high == Approx(model.residual_high + 0.5 * spread));
  }
  // fewer runs than features + 3: no model (each forecast would be its own fit)
  CHECK(calibrate_prefixes(family(config, 7, -0.012, -0.04, 0.08, 0.16), config.early_stop).by_rows.empty());
}

TEST_CASE("early stop calibration: runs that differ only in scale are forecast exactly", "[early_stop]") {
  auto config = window_config();
  config.early_stop.calibration_widening = 0.0;
  const auto calibration = calibrate_prefixes(family(config, 10, -0.01, -0.05, 0.1, 0.1), config.early_stop);
  REQUIRE_FALSE(calibration.by_rows.empty());
  double widest = 0.0;
  for (const auto& [rows, model] : calibration.by_rows) widest = std::max(widest, model.residual_high - model.residual_low);
  std::cout << "one time scale: widest leave-one-out band " << widest << " (of ln|dV_inf|)\n";
  CHECK(widest < 1e-6);  // ln|ΔV∞| = ln|ΔV(t)| − ln(1 − e^(−t/τ)): one line through every run
}

TEST_CASE("early stop calibration: the forecast keeps a run the prefix sigma would stop, and stops a miss sooner",
          "[early_stop]") {
  const auto config = window_config();
  const auto calibration = still_rising_calibration(config);
  REQUIRE(calibration.model(10, config.early_stop.calibration_min_runs));

  // A run whose ΔV∞ is −0.026 m/s (inside the window), τ = 0.15 s, judged 0.9 s into its 1 s: its
  // own prefix fit (±σ) finds the fast rise only and calls it a miss; the forecast keeps it.
  const auto would_hit = exponential_history(-0.026, 0.15, 45, 2e-5, kSlowShare);
  const auto by_sigma = early_stop_verdict(would_hit, config, nullptr);
  REQUIRE(by_sigma);
  std::cout << "the prefix sigma rule on a run that hits: " << by_sigma->describe(config) << "\n";
  CHECK_FALSE(by_sigma->calibrated);
  CHECK(by_sigma->decision_time_s >= 0.8 - 1e-12);
  check_kept(early_stop_verdict(would_hit, config, &calibration), config);

  // A run ending at −0.015 m/s: a miss. Stopped at a prefix far before min_simulated_time_s, with an
  // interval that holds the truth.
  const auto misses = exponential_history(-0.015, 0.12, 50, 2e-5, kSlowShare);
  const auto calibrated = early_stop_verdict(misses, config, &calibration);
  REQUIRE(calibrated);
  CHECK(calibrated->calibrated);
  CHECK(calibrated->decision_time_s < 0.5);
  CHECK(calibrated->forecast_low_m_s > config.window_high());  // entirely above the window
  CHECK(calibrated->forecast_low_m_s <= -0.015);
  CHECK(calibrated->forecast_high_m_s >= -0.015);
  CHECK(calibrated->delta_v_inf_m_s == Approx(0.5 * (calibrated->forecast_low_m_s + calibrated->forecast_high_m_s)));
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

  // Too few calibrating runs: no verdict, so the run goes on and teaches the runs after it; with
  // sigma_fallback the prefix fit's ±σ decides instead (and waits for its time).
  auto strict = config;
  strict.early_stop.calibration_min_runs = 17;
  CHECK_FALSE(early_stop_verdict(misses, strict, &calibration));
  strict.early_stop.sigma_fallback = true;
  const auto fallback = early_stop_verdict(misses, strict, &calibration);
  REQUIRE(fallback);
  CHECK_FALSE(fallback->calibrated);
  CHECK(fallback->decision_time_s >= 0.8 - 1e-12);
}

TEST_CASE("early stop calibration: which runs teach which (earlier scans, and the own scan's earlier picks)",
          "[early_stop]") {
  using deflect::db::RunRecord;
  using deflect::db::ScanRecord;
  std::vector<ScanRecord> scans(3);
  for (int s = 0; s < 3; ++s) scans[static_cast<std::size_t>(s)].id = 10 + s, scans[static_cast<std::size_t>(s)].index = s;
  std::vector<RunRecord> runs;
  // scan 10: runs 1–6; scan 11: runs 7–10; scan 12: runs 11–15; run 16 re-runs run 3 in scan 11
  const auto add = [&](std::int64_t id, std::int64_t scan) {
    RunRecord r;
    r.id = id, r.scan_id = scan;
    runs.push_back(r);
  };
  for (std::int64_t id = 1; id <= 6; ++id) add(id, 10);
  for (std::int64_t id = 7; id <= 10; ++id) add(id, 11);
  for (std::int64_t id = 11; id <= 15; ++id) add(id, 12);
  add(16, 11);
  runs.back().rerun_of = 3;
  const auto of = [&](std::int64_t id) { return runs[static_cast<std::size_t>(id - 1)]; };

  // run 14 (4th of scan 12), overlap 2, lag 2: scans 10 and 11 but runs 9 and 10, plus runs 11 and 12
  CHECK(runs_calibrating(of(14), scans, runs, 2, 2) == std::set<std::int64_t>{1, 2, 3, 4, 5, 6, 7, 8, 11, 12});
  // without learning within the scan: the scan's own set (runs_learned_by)
  CHECK(runs_calibrating(of(14), scans, runs, 2, 0) == runs_learned_by(2, scans, runs, 2));
  // the first scan's 2nd run learns from nothing; its 5th from its 1st … 3rd
  CHECK(runs_calibrating(of(2), scans, runs, 2, 2).empty());
  CHECK(runs_calibrating(of(5), scans, runs, 2, 2) == std::set<std::int64_t>{1, 2, 3});
  // re-runs are never stopped early: they learn from nothing
  CHECK(runs_calibrating(runs.back(), scans, runs, 2, 2).empty());
}

TEST_CASE("early stop calibration: no forecast outside the teaching runs' span; overshoots need the prefix fit's word",
          "[early_stop]") {
  const auto config = window_config();
  const auto calibration = still_rising_calibration(config);

  // A history that rose within 0.02 s and is flat at −0.0262 m/s (inside the window): a shape none
  // of the teaching runs has. Its leverage is beyond theirs, so the forecast does not judge it (and
  // without sigma_fallback nothing else does).
  const auto flat = exponential_history(-0.0262, 0.02, 50, 2e-5);
  const auto* model = calibration.model(10, config.early_stop.calibration_min_runs);
  REQUIRE(model);
  const auto shape = prefix_shape(flat, 10);
  REQUIRE(shape);
  std::cout << "flat history: leverage " << model->leverage(shape->features) << " against the teaching runs' largest "
            << model->max_leverage << "\n";
  CHECK(model->leverage(shape->features) > model->max_leverage);
  check_kept(early_stop_verdict(flat, config, &calibration), config);

  // A run that ends inside the window (ΔV∞ −0.0265 m/s) but flattens sooner than the teaching runs
  // (30 % slow share, τ = 0.15 s): at 10 rows, inside their span, the forecast puts it beyond the
  // window's far side, while its own prefix fit does not. The fit's word keeps it.
  const auto flattening = exponential_history(-0.0265, 0.15, 50, 2e-5, 0.3);
  const auto* first = calibration.model(10, config.early_stop.calibration_min_runs);
  const auto early = prefix_shape(flattening, 10);
  REQUIRE(early);
  CHECK(first->leverage(early->features) <= first->max_leverage);
  double forecast = 0.0;
  for (std::size_t k = 0; k < kPrefixFeatures; ++k) forecast += first->weights[k] * early->features[k];
  const double nearest_m_s = -std::exp(forecast + first->residual_low);  // the interval's edge nearest zero
  const std::span<const double> t(flattening.time_s.data(), 10), y(flattening.delta_v_m_s.data(), 10);
  const auto early_fit = deflect::extrapolate::fit_history(t, y);
  std::cout << "flattening run at 10 rows: forecast interval ends at " << nearest_m_s << " m/s, prefix fit "
            << early_fit.asymptote << " m/s, window [" << config.window_low() << ", " << config.window_high() << "]\n";
  CHECK(nearest_m_s < config.window_low());
  CHECK(early_fit.asymptote > config.window_low());
  check_kept(early_stop_verdict(flattening, config, &calibration), config);

  // A run rising to −0.040 m/s: beyond the window's far side. It is stopped, and only at a prefix
  // whose own trustworthy fit also lies beyond the window.
  const auto overshoot = exponential_history(-0.040, 0.1, 50, 2e-5, kSlowShare);
  const auto verdict = early_stop_verdict(overshoot, config, &calibration);
  REQUIRE(verdict);
  CHECK(verdict->calibrated);
  CHECK(verdict->forecast_high_m_s < config.window_low());
  CHECK(verdict->fit.trustworthy);
  CHECK(verdict->prefix_delta_v_inf_m_s < config.window_low());
  std::cout << "overshoot verdict: " << verdict->describe(config) << "\n";
}

