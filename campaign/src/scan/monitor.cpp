// Reading run histories and judging them with the early-stop rule (monitor.hpp).
#include "deflect/campaign/monitor.hpp"

#include "deflect/extrapolate/history_fit.hpp"
#include "deflect/solver/output.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace deflect::campaign {

namespace {

namespace fs = std::filesystem;

std::optional<std::size_t> column(const solver::output::HistoryData& data, const std::string& name) {
  const auto it = std::find(data.names.begin(), data.names.end(), name);
  if (it == data.names.end()) return std::nullopt;
  return static_cast<std::size_t>(it - data.names.begin());
}

}  // namespace

std::optional<RunHistory> read_run_history(const fs::path& run_dir) {
  const fs::path history_path = run_dir / "history.h5";
  const fs::path csv_path = solver::output::history_csv_path_for(history_path.string());
  std::error_code ec;
  if (!fs::exists(csv_path, ec)) return std::nullopt;
  solver::output::HistoryData data;
  try {
    data = solver::output::read_history_csv(csv_path.string());
  } catch (const std::exception& e) {
    throw std::runtime_error("history " + csv_path.string() + " is unreadable: " + e.what());
  }
  if (data.names.empty()) return std::nullopt;  // header not written yet
  const auto t = column(data, "time") ? column(data, "time") : column(data, "t");
  const auto dv = column(data, "delta_v");
  if (!t || !dv) throw std::runtime_error("history " + csv_path.string() + " lacks the time and delta_v columns");
  const auto beta = column(data, "beta");
  const auto value = [&](const std::vector<double>& row, std::optional<std::size_t> c) {
    return c && *c < row.size() ? row[*c] : 0.0;
  };
  const auto asteroid_mass = column(data, "asteroid_mass"), ejecta_mass = column(data, "ejecta_mass"),
             damaged = column(data, "damaged_mass_fraction"), energy = column(data, "total_energy"),
             step = column(data, "step"), dt = column(data, "dt");
  RunHistory history;
  for (const auto& row : data.rows) {
    if (row.size() != data.names.size()) continue;
    const double time = row[*t];
    if (!std::isfinite(time) || !std::isfinite(row[*dv])) continue;
    if (!history.time_s.empty() && time <= history.time_s.back()) continue;
    history.time_s.push_back(time);
    history.delta_v_m_s.push_back(row[*dv]);
    if (beta) history.beta.push_back(row[*beta]);
    db::HistorySample sample;
    sample.time_s = time;
    sample.delta_v_m_s = row[*dv];
    sample.beta = value(row, beta);
    sample.asteroid_mass_kg = value(row, asteroid_mass);
    sample.ejecta_mass_kg = value(row, ejecta_mass);
    sample.damaged_mass_fraction = value(row, damaged);
    sample.total_energy_J = value(row, energy);
    sample.step = static_cast<std::int64_t>(std::llround(value(row, step)));
    sample.dt_s = value(row, dt);
    history.samples.push_back(sample);
  }
  return history;
}

std::string EarlyStopVerdict::describe(const CampaignConfig& config) const {
  std::ostringstream out;
  out.precision(4);
  out << "early stop at t = " << decision_time_s << " s: ";
  if (calibrated) {
    out << "dV_inf forecast in [" << std::min(forecast_low_m_s, forecast_high_m_s) << ", "
        << std::max(forecast_low_m_s, forecast_high_m_s) << "] m/s (prefix fit " << prefix_delta_v_inf_m_s
        << " m/s scaled by the campaign's finished runs)";
  } else {
    out << "dV_inf = " << delta_v_inf_m_s << " +- " << delta_v_inf_stderr_m_s << " m/s; the interval +-"
        << config.early_stop.margin_sigma << " sigma";
  }
  out << " lies outside the target window [" << config.window_low() << ", " << config.window_high() << "] m/s";
  return out.str();
}

namespace {

// The prefix grid of the rule: k·check_every_rows rows, at least min_rows.
std::size_t first_prefix_after(std::size_t evaluated_rows, const EarlyStopConfig& rule) {
  const auto stride = static_cast<std::size_t>(rule.check_every_rows);
  return (evaluated_rows / stride + 1) * stride;
}

}  // namespace

std::vector<PrefixRatio> prefix_ratios(const RunHistory& history, std::optional<double> final_delta_v_inf,
                                       const EarlyStopConfig& rule) {
  std::vector<PrefixRatio> out;
  if (!final_delta_v_inf || !std::isfinite(*final_delta_v_inf)) return out;
  const auto stride = static_cast<std::size_t>(rule.check_every_rows);
  // The last prefix is the whole history (ratio 1 by construction): it teaches nothing.
  for (std::size_t rows = first_prefix_after(0, rule); rows < history.rows(); rows += stride) {
    if (rows < static_cast<std::size_t>(rule.min_rows)) continue;
    const std::span<const double> t(history.time_s.data(), rows), y(history.delta_v_m_s.data(), rows);
    const auto fit = extrapolate::fit_history(t, y);
    if (!fit.trustworthy || !std::isfinite(fit.asymptote) || fit.asymptote == 0.0) continue;
    out.push_back({rows, *final_delta_v_inf / fit.asymptote});
  }
  return out;
}

RunHistory history_from_samples(const std::vector<db::HistorySample>& samples) {
  RunHistory history;
  for (const auto& sample : samples) {
    history.time_s.push_back(sample.time_s);
    history.delta_v_m_s.push_back(sample.delta_v_m_s);
  }
  return history;
}

const PrefixCalibration::Band* PrefixCalibration::band(std::size_t rows, int min_runs) const {
  const auto it = by_rows.find(rows);
  return it != by_rows.end() && it->second.runs >= min_runs ? &it->second : nullptr;
}

PrefixCalibration calibrate_prefixes(const std::vector<std::vector<PrefixRatio>>& runs, const EarlyStopConfig& rule) {
  PrefixCalibration calibration;
  std::map<std::size_t, std::vector<double>> ratios;
  for (const auto& run : runs) {
    if (run.empty()) continue;
    ++calibration.runs;
    for (const auto& r : run) ratios[r.rows].push_back(r.ratio);
  }
  for (const auto& [rows, values] : ratios) {
    const auto [low, high] = std::minmax_element(values.begin(), values.end());
    const double width = *high - *low;
    calibration.by_rows[rows] = {*low - rule.calibration_widening * width, *high + rule.calibration_widening * width,
                                 static_cast<int>(values.size())};
  }
  return calibration;
}

std::optional<EarlyStopVerdict> evaluate_early_stop(const RunHistory& history, const CampaignConfig& config,
                                                    std::size_t& evaluated_rows, const PrefixCalibration* calibration) {
  const auto& rule = config.early_stop;
  if (!rule.enabled) {
    evaluated_rows = history.rows();
    return std::nullopt;
  }
  const auto stride = static_cast<std::size_t>(rule.check_every_rows);
  for (std::size_t rows = first_prefix_after(evaluated_rows, rule); rows <= history.rows(); rows += stride) {
    evaluated_rows = rows;
    if (rows < static_cast<std::size_t>(rule.min_rows)) continue;
    const auto* band = rule.calibrated && calibration ? calibration->band(rows, rule.calibration_min_runs) : nullptr;
    if (!band && history.time_s[rows - 1] < rule.min_simulated_time_s) continue;
    const std::span<const double> t(history.time_s.data(), rows), y(history.delta_v_m_s.data(), rows);
    const auto fit = extrapolate::fit_history(t, y);
    if (!fit.trustworthy || !std::isfinite(fit.asymptote) || !std::isfinite(fit.asymptote_stderr)) continue;
    double low = 0.0, high = 0.0;
    if (band) {
      // The campaign's finished runs went from a prefix ΔV∞ a to a final ΔV∞ within a·[low, high].
      low = std::min(fit.asymptote * band->low, fit.asymptote * band->high);
      high = std::max(fit.asymptote * band->low, fit.asymptote * band->high);
    } else {
      low = fit.asymptote - rule.margin_sigma * fit.asymptote_stderr;
      high = fit.asymptote + rule.margin_sigma * fit.asymptote_stderr;
    }
    if (low <= config.window_high() && high >= config.window_low()) continue;  // may still hit
    EarlyStopVerdict verdict;
    verdict.decision_rows = rows;
    verdict.decision_time_s = history.time_s[rows - 1];
    verdict.prefix_delta_v_inf_m_s = fit.asymptote;
    verdict.calibrated = band != nullptr;
    verdict.forecast_low_m_s = low;
    verdict.forecast_high_m_s = high;
    // What the surrogate learns from a stopped run: the band's middle (the prefix fit alone is biased
    // wherever ΔV(t) still grows), with a standard error of a quarter of the band.
    verdict.delta_v_inf_m_s = band ? 0.5 * (low + high) : fit.asymptote;
    verdict.delta_v_inf_stderr_m_s = band ? 0.25 * (high - low) : fit.asymptote_stderr;
    verdict.fit = fit;
    return verdict;
  }
  return std::nullopt;
}

std::optional<EarlyStopVerdict> early_stop_verdict(const RunHistory& history, const CampaignConfig& config,
                                                   const PrefixCalibration* calibration) {
  std::size_t evaluated = 0;
  return evaluate_early_stop(history, config, evaluated, calibration);
}

}  // namespace deflect::campaign
