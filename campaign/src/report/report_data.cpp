// The report's data: one JSON document holding what each figure draws, gathered from the database
// through the typed Store API (read-only) and with fit curves sampled by the extrapolation library.
#include "deflect/campaign/report.hpp"

#include "deflect/campaign/outcome.hpp"
#include "deflect/extrapolate/history_fit.hpp"
#include "deflect/version.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <vector>

namespace deflect::campaign {

namespace {

nlohmann::json optional_number(const std::optional<double>& x) {
  return x && std::isfinite(*x) ? nlohmann::json(*x) : nlohmann::json(nullptr);
}

std::string utc_now() {
  const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

std::optional<extrapolate::Model> model_from_name(const std::string& name) {
  if (name == extrapolate::model_name(extrapolate::Model::exponential)) return extrapolate::Model::exponential;
  if (name == extrapolate::model_name(extrapolate::Model::exponential_gaussian)) return extrapolate::Model::exponential_gaussian;
  return std::nullopt;
}

// A plotted value to `digits` significant digits: a figure a few hundred pixels wide resolves about
// 1/1000 of its range, so 5 digits draw exactly the same page with numbers half as long. Only the
// drawn series are rounded; every value the tables print keeps full precision.
double plot_value(double x, int digits) {
  if (!std::isfinite(x) || digits <= 0 || digits >= 17) return x;
  char text[40];
  std::snprintf(text, sizeof text, "%.*g", digits, x);
  return std::strtod(text, nullptr);
}

// Indices of at most max_points samples of n, evenly spread, the first and the last included.
std::vector<std::size_t> thinned_indices(std::size_t n, int max_points) {
  std::vector<std::size_t> out;
  const auto m = static_cast<std::size_t>(std::max(2, max_points));
  if (n <= m) {
    for (std::size_t i = 0; i < n; ++i) out.push_back(i);
    return out;
  }
  for (std::size_t k = 0; k < m; ++k) out.push_back((k * (n - 1) + (m - 1) / 2) / (m - 1));
  return out;
}

// The fitted ΔV(t), sampled from t = 0 to fit_extend × the last fitted time.
nlohmann::json fit_curve(const db::FitRecord& fit, const ReportOptions& options) {
  nlohmann::json out = {{"model", fit.model},
                        {"trustworthy", fit.trustworthy},
                        {"problems", fit.problems},
                        {"asymptote", optional_number(fit.asymptote)},
                        {"asymptote_stderr", optional_number(fit.asymptote_stderr)},
                        {"t", nlohmann::json::array()},
                        {"y", nlohmann::json::array()}};
  const auto model = model_from_name(fit.model);
  if (!model || fit.coefficients.size() != extrapolate::parameter_count(*model) || !(fit.t_max_s > 0)) return out;
  const Eigen::VectorXd c = Eigen::Map<const Eigen::VectorXd>(fit.coefficients.data(),
                                                               static_cast<Eigen::Index>(fit.coefficients.size()));
  const int n = std::max(2, options.curve_points);
  for (int k = 0; k < n; ++k) {
    const double t = fit.t_max_s * options.fit_extend * k / (n - 1);
    const double y = extrapolate::evaluate(*model, c, t);
    if (!std::isfinite(y)) continue;
    out["t"].push_back(plot_value(t, options.plot_digits));
    out["y"].push_back(plot_value(y, options.plot_digits));
  }
  return out;
}

}  // namespace

nlohmann::json report_data(const db::Store& store, std::int64_t campaign_id, const ReportOptions& options) {
  const auto campaign = store.campaign(campaign_id);
  nlohmann::json data;
  data["title"] = "deflect campaign " + campaign.name;
  data["generated_utc"] = utc_now();
  data["deflect_version"] = std::string(version_string) + " (" + git_revision + ")";
  data["db_path"] = store.path();
  data["campaign"] = {{"id", campaign.id},
                      {"name", campaign.name},
                      {"seed", campaign.seed},
                      {"axis_names", campaign.axis_names},
                      {"target_delta_v_m_s", optional_number(campaign.target_delta_v_m_s)},
                      {"target_tolerance_m_s", optional_number(campaign.target_tolerance_m_s)}};
  nlohmann::json scans = nlohmann::json::object();
  for (const auto& scan : store.scans(campaign_id)) scans[std::to_string(scan.id)] = {{"index", scan.index}, {"kind", scan.kind}};

  nlohmann::json runs = nlohmann::json::array();
  nlohmann::json counts = nlohmann::json::object();
  std::vector<double> axis_min(campaign.axis_names.size(), std::numeric_limits<double>::infinity());
  std::vector<double> axis_max(campaign.axis_names.size(), -std::numeric_limits<double>::infinity());
  int successful = 0;
  for (const auto& run : store.runs(campaign_id)) {
    // The figures are the search's; re-runs under other overrides have `deflect campaign rerun-report`.
    if (run.rerun_of) continue;
    const std::string state = db::to_string(run.state);
    counts[state] = counts.value(state, 0) + 1;
    const auto metrics = store.metrics(run.id);
    const auto dv_fit = store.fit(run.id, "delta_v");
    const auto beta_fit = store.fit(run.id, "beta");
    const auto history = store.history(run.id);

    nlohmann::json r;
    r["id"] = run.id;
    const auto scan_key = std::to_string(run.scan_id);
    r["scan"] = scans.contains(scan_key) ? scans[scan_key]["index"] : nlohmann::json(nullptr);
    r["state"] = state;
    r["attempt"] = run.attempt;
    r["reason"] = run.reason;
    r["parameters"] = nlohmann::json::object();
    for (std::size_t a = 0; a < campaign.axis_names.size(); ++a) {
      const auto it = run.parameters.find(campaign.axis_names[a]);
      if (it == run.parameters.end() || !std::isfinite(it->second)) continue;
      r["parameters"][campaign.axis_names[a]] = it->second;
      axis_min[a] = std::min(axis_min[a], it->second);
      axis_max[a] = std::max(axis_max[a], it->second);
    }
    nlohmann::json t = nlohmann::json::array(), dv = nlohmann::json::array(), beta = nlohmann::json::array();
    std::vector<const db::HistorySample*> drawable;
    for (const auto& sample : history)
      if (std::isfinite(sample.time_s) && std::isfinite(sample.delta_v_m_s)) drawable.push_back(&sample);
    // A panel has a few hundred pixels: more samples than that draw nothing new but fill the page.
    for (const auto i : thinned_indices(drawable.size(), options.max_history_points)) {
      const auto& sample = *drawable[i];
      t.push_back(plot_value(sample.time_s, options.plot_digits));
      dv.push_back(plot_value(sample.delta_v_m_s, options.plot_digits));
      beta.push_back(std::isfinite(sample.beta) ? nlohmann::json(plot_value(sample.beta, options.plot_digits))
                                                : nlohmann::json(nullptr));
    }
    r["history"] = {{"t", t}, {"delta_v", dv}, {"beta", beta}};
    r["fit"] = dv_fit ? fit_curve(*dv_fit, options) : nlohmann::json(nullptr);

    // The one success rule and best values (outcome.hpp), as query, status and the scan loop use them.
    const auto judgement = judge_run(campaign, run, metrics, dv_fit, beta_fit);
    r["delta_v_best_m_s"] = optional_number(judgement.delta_v.value);
    r["delta_v_best_is_extrapolated"] = judgement.delta_v.basis == DeltaVBasis::extrapolated;
    r["beta_best"] = optional_number(judgement.beta.value);
    r["verdict"] = to_string(judgement.verdict);
    if (metrics) {
      r["delta_v_end_m_s"] = optional_number(metrics->delta_v_m_s);
      r["delta_v_inf_stderr_m_s"] = optional_number(metrics->delta_v_inf_stderr_m_s);
      r["asteroid_mass_kg"] = optional_number(metrics->asteroid_mass_kg);
      r["initial_asteroid_mass_kg"] = optional_number(metrics->initial_asteroid_mass_kg);
      r["crater_width_x_m"] = optional_number(metrics->crater_width_x_m);
      r["crater_width_y_m"] = optional_number(metrics->crater_width_y_m);
      r["crater_depth_m"] = optional_number(metrics->crater_depth_m);
      r["simulated_time_s"] = optional_number(metrics->simulated_time_s);
      r["damaged_mass_fraction"] = optional_number(metrics->damaged_mass_fraction);
    }
    const bool success = judgement.success();
    r["successful"] = success;
    successful += success ? 1 : 0;
    runs.push_back(std::move(r));
  }
  nlohmann::json axes = nlohmann::json::array();
  for (std::size_t a = 0; a < campaign.axis_names.size(); ++a) {
    const bool seen = axis_min[a] <= axis_max[a];
    // A positive axis spanning two decades or more is drawn in log10, as the campaign samples such axes.
    const bool log = seen && axis_min[a] > 0 && axis_max[a] / axis_min[a] >= 100.0;
    axes.push_back({{"name", campaign.axis_names[a]},
                    {"log", log},
                    {"min", seen ? nlohmann::json(axis_min[a]) : nlohmann::json(nullptr)},
                    {"max", seen ? nlohmann::json(axis_max[a]) : nlohmann::json(nullptr)}});
  }
  data["axes"] = axes;
  data["counts"] = counts;
  data["successful_count"] = successful;
  data["runs"] = runs;
  return data;
}

}  // namespace deflect::campaign
