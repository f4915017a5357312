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
  out << "early stop at t = " << decision_time_s << " s: dV_inf = " << delta_v_inf_m_s << " +- "
      << delta_v_inf_stderr_m_s << " m/s; the interval +-" << config.early_stop.margin_sigma
      << " sigma lies outside the target window [" << config.window_low() << ", " << config.window_high() << "] m/s";
  return out.str();
}

std::optional<EarlyStopVerdict> evaluate_early_stop(const RunHistory& history, const CampaignConfig& config,
                                                    std::size_t& evaluated_rows) {
  const auto& rule = config.early_stop;
  if (!rule.enabled) {
    evaluated_rows = history.rows();
    return std::nullopt;
  }
  const auto stride = static_cast<std::size_t>(rule.check_every_rows);
  for (std::size_t rows = (evaluated_rows / stride + 1) * stride; rows <= history.rows(); rows += stride) {
    evaluated_rows = rows;
    if (rows < static_cast<std::size_t>(rule.min_rows)) continue;
    if (history.time_s[rows - 1] < rule.min_simulated_time_s) continue;
    const std::span<const double> t(history.time_s.data(), rows), y(history.delta_v_m_s.data(), rows);
    const auto fit = extrapolate::fit_history(t, y);
    if (!fit.trustworthy || !std::isfinite(fit.asymptote) || !std::isfinite(fit.asymptote_stderr)) continue;
    const double low = fit.asymptote - rule.margin_sigma * fit.asymptote_stderr;
    const double high = fit.asymptote + rule.margin_sigma * fit.asymptote_stderr;
    if (low <= config.window_high() && high >= config.window_low()) continue;  // may still hit
    EarlyStopVerdict verdict;
    verdict.decision_rows = rows;
    verdict.decision_time_s = history.time_s[rows - 1];
    verdict.delta_v_inf_m_s = fit.asymptote;
    verdict.delta_v_inf_stderr_m_s = fit.asymptote_stderr;
    verdict.fit = extrapolate::to_json(fit);
    return verdict;
  }
  return std::nullopt;
}

std::optional<EarlyStopVerdict> early_stop_verdict(const RunHistory& history, const CampaignConfig& config) {
  std::size_t evaluated = 0;
  return evaluate_early_stop(history, config, evaluated);
}

}  // namespace deflect::campaign
