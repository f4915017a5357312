// The campaign's translators into the store's records (deflect/campaign/translate.hpp).
#include "deflect/campaign/translate.hpp"

#include <cmath>
#include <stdexcept>

namespace deflect::campaign {

namespace {

std::optional<double> number_at(const nlohmann::json& object, const char* key, const std::string& where) {
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) return std::nullopt;
  if (!it->is_number()) throw std::invalid_argument(where + "/" + key + ": expected a number or null, got " + it->dump());
  const double value = it->get<double>();
  if (!std::isfinite(value)) return std::nullopt;
  return value;
}

std::optional<std::int64_t> integer_at(const nlohmann::json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) return std::nullopt;
  if (!it->is_number_integer()) throw std::invalid_argument(std::string("result.json: /") + key + ": expected an integer, got " + it->dump());
  return it->get<std::int64_t>();
}

std::optional<double> finite_or_empty(double x) {
  if (!std::isfinite(x)) return std::nullopt;
  return x;
}

}  // namespace

db::MetricsRecord metrics_from_result_json(const nlohmann::json& result) {
  if (!result.is_object()) throw std::invalid_argument("result.json: expected an object");
  db::MetricsRecord m;
  m.result = result;
  if (const auto it = result.find("status"); it != result.end() && it->is_string()) m.status = it->get<std::string>();
  const nlohmann::json empty = nlohmann::json::object();
  const auto metrics_it = result.find("metrics");
  if (metrics_it != result.end() && !metrics_it->is_object() && !metrics_it->is_null())
    throw std::invalid_argument("result.json: /metrics: expected an object");
  const nlohmann::json& metrics = (metrics_it != result.end() && metrics_it->is_object()) ? *metrics_it : empty;
  const std::string where = "result.json: /metrics";
  m.delta_v_m_s = number_at(metrics, "delta_v_m_s", where);
  m.beta = number_at(metrics, "beta", where);
  m.asteroid_mass_kg = number_at(metrics, "asteroid_mass_kg", where);
  m.initial_asteroid_mass_kg = number_at(metrics, "initial_asteroid_mass_kg", where);
  m.ejecta_mass_kg = number_at(metrics, "ejecta_mass_kg", where);
  m.damaged_mass_fraction = number_at(metrics, "damaged_mass_fraction", where);
  m.crater_width_x_m = number_at(metrics, "crater_width_x_m", where);
  m.crater_width_y_m = number_at(metrics, "crater_width_y_m", where);
  m.crater_depth_m = number_at(metrics, "crater_depth_m", where);
  m.simulated_time_s = number_at(metrics, "simulated_time_s", where);
  m.particles = integer_at(result, "particles");
  m.ranks = integer_at(result, "ranks");
  m.steps = integer_at(result, "steps");
  return m;
}

db::FitRecord fit_record(const extrapolate::HistoryFit& fit, std::string quantity) {
  db::FitRecord record;
  record.quantity = std::move(quantity);
  record.asymptote = finite_or_empty(fit.asymptote);
  record.asymptote_stderr = finite_or_empty(fit.asymptote_stderr);
  record.trustworthy = fit.trustworthy;
  record.problems = fit.problems;
  record.point_count = static_cast<std::int64_t>(fit.point_count);
  record.t_max_s = std::isfinite(fit.t_max) ? fit.t_max : 0.0;
  if (!fit.chosen) {
    record.model = "none";
    return record;
  }
  const auto& chosen = *fit.chosen;
  record.model = extrapolate::model_name(chosen.model);
  for (Eigen::Index i = 0; i < chosen.parameters.size(); ++i) record.coefficients.push_back(chosen.parameters[i]);
  // The covariance travels whole (the JSON of to_json carries only standard errors).
  for (Eigen::Index i = 0; i < chosen.covariance.rows(); ++i) {
    std::vector<double> row;
    for (Eigen::Index j = 0; j < chosen.covariance.cols(); ++j) row.push_back(chosen.covariance(i, j));
    record.covariance.push_back(std::move(row));
  }
  return record;
}

}  // namespace deflect::campaign
