// Run states, their transitions, and the readers of the run contract's JSON.
#include "deflect/db/errors.hpp"
#include "deflect/db/records.hpp"
#include "deflect/db/store.hpp"

#include <array>
#include <cmath>
#include <utility>

namespace deflect::db {

namespace {
constexpr std::array<std::pair<RunState, const char*>, 6> state_names{{
    {RunState::planned, "planned"},
    {RunState::submitted, "submitted"},
    {RunState::running, "running"},
    {RunState::finished, "finished"},
    {RunState::stopped_early, "stopped_early"},
    {RunState::failed, "failed"},
}};
}  // namespace

const char* to_string(RunState state) {
  for (const auto& [s, name] : state_names)
    if (s == state) return name;
  return "unknown";
}

RunState run_state_from_string(std::string_view name) {
  for (const auto& [s, n] : state_names)
    if (name == n) return s;
  throw DbError("unknown run state '" + std::string(name) +
                "' (expected planned, submitted, running, finished, stopped_early or failed)");
}

bool is_final(RunState state) { return state == RunState::finished || state == RunState::stopped_early; }

bool is_allowed_transition(RunState from, RunState to) {
  using S = RunState;
  switch (from) {
    case S::planned:
      return to == S::submitted || to == S::failed;
    case S::submitted:
    case S::running:
      // A lost job is submitted again; a job may end before the monitor ever saw it running.
      return to == S::submitted || to == S::running || to == S::finished || to == S::stopped_early ||
             to == S::failed;
    case S::failed:
      return to == S::submitted;  // a retry, counted as one more attempt
    case S::finished:
    case S::stopped_early:
      return false;
  }
  return false;
}

const char* to_string(JournalMode mode) {
  switch (mode) {
    case JournalMode::automatic: return "auto";
    case JournalMode::wal: return "wal";
    case JournalMode::rollback: return "rollback";
  }
  return "unknown";
}

JournalMode journal_mode_from_string(std::string_view name) {
  if (name == "auto" || name == "automatic") return JournalMode::automatic;
  if (name == "wal") return JournalMode::wal;
  if (name == "rollback" || name == "delete") return JournalMode::rollback;
  throw DbError("unknown journal mode '" + std::string(name) + "' (expected auto, wal or rollback)");
}

namespace {

std::optional<double> number_at(const nlohmann::json& object, const char* key, const char* where) {
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) return std::nullopt;
  if (!it->is_number()) throw DbError(std::string(where) + "/" + key + ": expected a number or null, got " + it->dump());
  const double value = it->get<double>();
  if (!std::isfinite(value)) return std::nullopt;
  return value;
}

std::optional<std::int64_t> integer_at(const nlohmann::json& object, const char* key, const char* where) {
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) return std::nullopt;
  if (!it->is_number_integer()) throw DbError(std::string(where) + "/" + key + ": expected an integer, got " + it->dump());
  return it->get<std::int64_t>();
}

}  // namespace

MetricsRecord metrics_from_result_json(const nlohmann::json& result) {
  if (!result.is_object()) throw DbError("result.json: expected an object");
  MetricsRecord m;
  m.result = result;
  if (const auto it = result.find("status"); it != result.end() && it->is_string()) m.status = it->get<std::string>();
  const nlohmann::json empty = nlohmann::json::object();
  const auto metrics_it = result.find("metrics");
  if (metrics_it != result.end() && !metrics_it->is_object() && !metrics_it->is_null())
    throw DbError("result.json: /metrics: expected an object");
  const nlohmann::json& metrics = (metrics_it != result.end() && metrics_it->is_object()) ? *metrics_it : empty;
  const char* where = "result.json: /metrics";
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
  m.particles = integer_at(result, "particles", "result.json: ");
  m.ranks = integer_at(result, "ranks", "result.json: ");
  m.steps = integer_at(result, "steps", "result.json: ");
  return m;
}

FitRecord fit_from_json(const nlohmann::json& fit, std::string quantity) {
  if (!fit.is_object()) throw DbError("fit: expected the object of extrapolate::to_json");
  FitRecord record;
  record.quantity = std::move(quantity);
  record.asymptote = number_at(fit, "dv_inf", "fit");
  record.asymptote_stderr = number_at(fit, "dv_inf_stderr", "fit");
  record.trustworthy = fit.value("trustworthy", false);
  record.point_count = fit.value("points", std::int64_t{0});
  record.t_max_s = number_at(fit, "t_max", "fit").value_or(0.0);
  if (const auto it = fit.find("problems"); it != fit.end() && it->is_array())
    for (const auto& p : *it) record.problems.push_back(p.is_string() ? p.get<std::string>() : p.dump());
  const auto chosen = fit.find("chosen");
  if (chosen == fit.end() || chosen->is_null()) {
    record.model = "none";
    return record;
  }
  if (!chosen->is_object() || !chosen->contains("model") || !chosen->contains("parameters"))
    throw DbError("fit: /chosen: expected {model, parameters, ...}");
  record.model = chosen->at("model").get<std::string>();
  for (const auto& c : chosen->at("parameters"))
    record.coefficients.push_back(c.is_number() ? c.get<double>() : std::nan(""));
  return record;
}

}  // namespace deflect::db
