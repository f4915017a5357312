// Reading run histories and judging them with the early-stop rule (monitor.hpp).
#include "deflect/campaign/monitor.hpp"

#include "deflect/extrapolate/history_fit.hpp"
#include "deflect/solver/output.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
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
        << std::max(forecast_low_m_s, forecast_high_m_s) << "] m/s (forecast from the prefix's shape by the "
        << "campaign's finished runs; the prefix fit alone says " << prefix_delta_v_inf_m_s << " m/s)";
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

std::optional<PrefixShape> prefix_shape(const RunHistory& history, std::size_t rows) {
  if (rows == 0 || rows > history.rows()) return std::nullopt;
  const std::span<const double> t(history.time_s.data(), rows), y(history.delta_v_m_s.data(), rows);
  const double t_end = t.back();
  const auto at = [&](double time) {
    if (time <= t.front()) return y.front();
    const auto upper = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), time) - t.begin());
    if (upper >= rows) return y.back();
    const double w = (time - t[upper - 1]) / (t[upper] - t[upper - 1]);
    return y[upper - 1] + w * (y[upper] - y[upper - 1]);
  };
  const double now = y.back();
  PrefixShape shape;
  shape.rows = rows;
  shape.sign = now < 0.0 ? -1.0 : 1.0;
  shape.features[0] = 1.0;
  shape.features[1] = std::log(std::abs(now));
  const double fractions[] = {0.75, 0.5, 0.25};
  for (std::size_t k = 0; k < 3; ++k) {
    const double earlier = at(fractions[k] * t_end);
    // ΔV that changed sign, or was still zero, carries no growth rate a ratio could express
    if (!(earlier * now > 0.0)) return std::nullopt;
    shape.features[2 + k] = std::log(now / earlier);
  }
  for (const double f : shape.features)
    if (!std::isfinite(f)) return std::nullopt;
  return shape;
}

std::optional<CalibrationRun> calibration_run(const RunHistory& history, std::optional<double> final_delta_v_inf,
                                              const EarlyStopConfig& rule) {
  if (!final_delta_v_inf || !std::isfinite(*final_delta_v_inf) || *final_delta_v_inf == 0.0) return std::nullopt;
  CalibrationRun run;
  run.final_delta_v_inf_m_s = *final_delta_v_inf;
  const auto stride = static_cast<std::size_t>(rule.check_every_rows);
  // The last prefix is the whole history, whose answer is its own: it teaches nothing.
  for (std::size_t rows = first_prefix_after(0, rule); rows < history.rows(); rows += stride) {
    if (rows < static_cast<std::size_t>(rule.min_rows)) continue;
    if (auto shape = prefix_shape(history, rows)) run.prefixes.push_back(*shape);
  }
  return run;
}

RunHistory history_from_samples(const std::vector<db::HistorySample>& samples) {
  RunHistory history;
  for (const auto& sample : samples) {
    history.time_s.push_back(sample.time_s);
    history.delta_v_m_s.push_back(sample.delta_v_m_s);
  }
  return history;
}

const PrefixCalibration::Model* PrefixCalibration::model(std::size_t rows, int min_runs) const {
  const auto it = by_rows.find(rows);
  return it != by_rows.end() && it->second.runs >= min_runs ? &it->second : nullptr;
}

double PrefixCalibration::Model::leverage(const std::array<double, kPrefixFeatures>& x) const {
  double h = 0.0;
  for (std::size_t r = 0; r < kPrefixFeatures; ++r)
    for (std::size_t c = 0; c < kPrefixFeatures; ++c) h += x[r] * inverse_normal[r * kPrefixFeatures + c] * x[c];
  return h;
}

namespace {

// Least squares with a faint ridge (the growth features are nearly collinear when every run has
// the same time scale), and its exact leave-one-out residuals e_i / (1 − h_ii). Returns nullopt
// when a run is its own model (h_ii → 1): too few runs for the features to be forecast honestly.
std::optional<PrefixCalibration::Model> fit_forecast(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, double widening) {
  const auto n = x.rows();
  Eigen::MatrixXd normal = x.transpose() * x;
  const double ridge = 1e-8 * normal.trace() / static_cast<double>(kPrefixFeatures);
  normal.diagonal().array() += ridge;
  const Eigen::LDLT<Eigen::MatrixXd> solver(normal);
  if (solver.info() != Eigen::Success) return std::nullopt;
  const Eigen::VectorXd weights = solver.solve(x.transpose() * y);
  const Eigen::MatrixXd projected = solver.solve(x.transpose());  // (XᵀX + λ)⁻¹ Xᵀ
  double low = std::numeric_limits<double>::infinity(), high = -low, max_leverage = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double leverage = x.row(i).dot(projected.col(i));
    if (!(1.0 - leverage > 1e-6)) return std::nullopt;
    max_leverage = std::max(max_leverage, leverage);
    const double residual = (y(i) - x.row(i).dot(weights)) / (1.0 - leverage);
    low = std::min(low, residual);
    high = std::max(high, residual);
  }
  if (!std::isfinite(low) || !std::isfinite(high)) return std::nullopt;
  PrefixCalibration::Model model;
  for (std::size_t k = 0; k < kPrefixFeatures; ++k) model.weights[k] = weights(static_cast<Eigen::Index>(k));
  const double spread = high - low;
  model.residual_low = low - widening * spread;
  model.residual_high = high + widening * spread;
  model.runs = static_cast<int>(n);
  const Eigen::MatrixXd inverse = solver.solve(Eigen::MatrixXd::Identity(normal.rows(), normal.cols()));
  for (std::size_t r = 0; r < kPrefixFeatures; ++r)
    for (std::size_t c = 0; c < kPrefixFeatures; ++c)
      model.inverse_normal[r * kPrefixFeatures + c] = inverse(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
  model.max_leverage = max_leverage;
  return model;
}

}  // namespace

PrefixCalibration calibrate_prefixes(const std::vector<CalibrationRun>& runs, const EarlyStopConfig& rule) {
  PrefixCalibration calibration;
  // per prefix length: (features, ln|final ΔV∞|) of the runs whose prefix and final agree in sign
  std::map<std::size_t, std::vector<std::pair<const PrefixShape*, double>>> samples;
  for (const auto& run : runs) {
    ++calibration.runs;
    for (const auto& shape : run.prefixes)
      if (shape.sign * run.final_delta_v_inf_m_s > 0.0) samples[shape.rows].emplace_back(&shape, std::log(std::abs(run.final_delta_v_inf_m_s)));
  }
  for (const auto& [rows, lessons] : samples) {
    // more runs than features by a margin, else every leave-one-out forecast is an extrapolation
    if (lessons.size() < kPrefixFeatures + 3) continue;
    Eigen::MatrixXd x(static_cast<Eigen::Index>(lessons.size()), static_cast<Eigen::Index>(kPrefixFeatures));
    Eigen::VectorXd y(static_cast<Eigen::Index>(lessons.size()));
    for (std::size_t i = 0; i < lessons.size(); ++i) {
      for (std::size_t k = 0; k < kPrefixFeatures; ++k)
        x(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = lessons[i].first->features[k];
      y(static_cast<Eigen::Index>(i)) = lessons[i].second;
    }
    if (auto model = fit_forecast(x, y, rule.calibration_widening)) calibration.by_rows[rows] = *model;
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
    const auto* model = rule.calibrated && calibration ? calibration->model(rows, rule.calibration_min_runs) : nullptr;
    const auto shape = model ? prefix_shape(history, rows) : std::nullopt;
    if (!shape || model->leverage(shape->features) > model->max_leverage) model = nullptr;
    if (!model && calibration && rule.calibrated && !rule.sigma_fallback) continue;
    if (!model && history.time_s[rows - 1] < rule.min_simulated_time_s) continue;
    const std::span<const double> t(history.time_s.data(), rows), y(history.delta_v_m_s.data(), rows);
    double low = 0.0, high = 0.0, middle = 0.0, stderr_m_s = 0.0;
    std::optional<extrapolate::HistoryFit> fit;
    if (model) {
      double forecast = 0.0;
      for (std::size_t k = 0; k < kPrefixFeatures; ++k) forecast += model->weights[k] * shape->features[k];
      const double a = shape->sign * std::exp(forecast + model->residual_low);
      const double b = shape->sign * std::exp(forecast + model->residual_high);
      low = std::min(a, b);
      high = std::max(a, b);
      // What the surrogate learns from a stopped run: the interval's middle, with a quarter of its
      // width as the standard error.
      middle = 0.5 * (low + high);
      stderr_m_s = 0.25 * (high - low);
    } else {
      fit = extrapolate::fit_history(t, y);
      if (!fit->trustworthy || !std::isfinite(fit->asymptote) || !std::isfinite(fit->asymptote_stderr)) continue;
      low = fit->asymptote - rule.margin_sigma * fit->asymptote_stderr;
      high = fit->asymptote + rule.margin_sigma * fit->asymptote_stderr;
      middle = fit->asymptote;
      stderr_m_s = fit->asymptote_stderr;
    }
    if (low <= config.window_high() && high >= config.window_low()) continue;  // may still hit
    if (!fit) fit = extrapolate::fit_history(t, y);  // kept with the stopped run, whatever its quality
    if (model) {
      // Beyond the window's far side (|ΔV∞| too large) the forecast alone is not enough: the prefix's
      // own fit, which under-predicts |ΔV∞| wherever ΔV(t) still grows, must say so too. A history
      // that flattens early is where a forecast learned from runs still rising overshoots.
      const auto beyond_far_side = [&](double dv) {
        return shape->sign < 0.0 ? dv < config.window_low() : dv > config.window_high();
      };
      const bool fit_beyond = fit->trustworthy && std::isfinite(fit->asymptote) && beyond_far_side(fit->asymptote);
      if (beyond_far_side(shape->sign < 0.0 ? high : low) && !fit_beyond) continue;
    }
    EarlyStopVerdict verdict;
    verdict.decision_rows = rows;
    verdict.decision_time_s = history.time_s[rows - 1];
    verdict.prefix_delta_v_inf_m_s = fit->asymptote;
    verdict.calibrated = model != nullptr;
    verdict.forecast_low_m_s = low;
    verdict.forecast_high_m_s = high;
    verdict.delta_v_inf_m_s = middle;
    verdict.delta_v_inf_stderr_m_s = stderr_m_s;
    verdict.fit = *fit;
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
