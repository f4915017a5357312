// `deflect query`: rows, derived columns, filters and ranges (docs/query.md).
#include "deflect/campaign/query.hpp"

#include "deflect/campaign/outcome.hpp"

#include "deflect/campaign/rerun.hpp"
#include "deflect/solver/materials/material_table.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

namespace deflect::campaign {

ValueRange parse_value_range(const std::string& text) {
  const auto colon = text.find(':');
  if (colon == std::string::npos || text.find(':', colon + 1) != std::string::npos)
    throw std::invalid_argument("'" + text + "' is not a range MIN:MAX (either side may be empty)");
  const auto number = [&](const std::string& part) -> std::optional<double> {
    if (part.empty()) return std::nullopt;
    std::size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != part.size() || !std::isfinite(value))
      throw std::invalid_argument("'" + part + "' in range '" + text + "' is not a number");
    return value;
  };
  ValueRange range{number(text.substr(0, colon)), number(text.substr(colon + 1))};
  if (range.min && range.max && *range.min > *range.max)
    throw std::invalid_argument("range '" + text + "' is empty (MIN > MAX)");
  return range;
}

double parse_fraction(const std::string& text) {
  const bool percent = !text.empty() && text.back() == '%';
  const std::string number = percent ? text.substr(0, text.size() - 1) : text;
  std::size_t used = 0;
  double value = -1.0;
  try {
    value = std::stod(number, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != number.size() || !std::isfinite(value) || value < 0)
    throw std::invalid_argument("'" + text + "' is not a fraction (e.g. 0.1 or 10%)");
  return percent ? value / 100.0 : value;
}

std::optional<double> poisson_ratio(std::optional<double> K, std::optional<double> G) {
  // Isotropic elasticity: ν = (3K − 2G) / (2 (3K + G)).
  if (!K || !G || *K + *G <= 0) return std::nullopt;
  return (3.0 * *K - 2.0 * *G) / (2.0 * (3.0 * *K + *G));
}

bool poisson_ratio_doubtful(double nu) { return nu < 0.0 || nu > 0.45; }

std::string strength_class(std::optional<double> Y_s0_Pa, std::optional<double> G_s0_Pa) {
  if (!Y_s0_Pa || !G_s0_Pa) return "unknown";
  const bool strong_y = *Y_s0_Pa >= strong_yield_threshold_Pa;
  const bool strong_g = *G_s0_Pa >= strong_shear_modulus_threshold_Pa;
  if (strong_y && strong_g) return "strong";
  if (!strong_y && !strong_g) return "weak";
  return "mixed";
}

namespace {

nlohmann::json number_or_null(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }

std::optional<double> number_at(const nlohmann::json& doc, const char* pointer) {
  const nlohmann::json::json_pointer p(pointer);
  if (!doc.contains(p)) return std::nullopt;
  const auto& v = doc.at(p);
  if (!v.is_number()) return std::nullopt;
  return v.get<double>();
}

// The run template and its bindings, as the campaign config of the run contract holds them: the
// document minus "campaign", with /campaign/bindings = [{axis, pointer, transform}].
struct SpecMaker {
  nlohmann::json run_template = nlohmann::json::object();
  struct Binding {
    std::string axis, pointer;
    bool negate = false;
  };
  std::vector<Binding> bindings;

  explicit SpecMaker(const nlohmann::json& config) {
    if (!config.is_object()) return;
    for (const auto& [key, value] : config.items())
      if (key != "campaign" && key != "truth" && key != "description" && (key.empty() || key[0] != '_'))
        run_template[key] = value;
    const nlohmann::json::json_pointer where("/campaign/bindings");
    if (config.contains(where) && config.at(where).is_array())
      for (const auto& b : config.at(where))
        if (b.is_object() && b.contains("axis") && b.contains("pointer"))
          bindings.push_back({b.at("axis").get<std::string>(), b.at("pointer").get<std::string>(),
                              b.value("transform", std::string()) == "negate"});
  }

  [[nodiscard]] nlohmann::json spec_for(const db::Parameters& parameters) const {
    nlohmann::json spec = run_template;
    for (const auto& b : bindings) {
      const auto it = parameters.find(b.axis);
      if (it == parameters.end()) continue;
      try {
        spec[nlohmann::json::json_pointer(b.pointer)] = b.negate ? -it->second : it->second;
      } catch (const nlohmann::json::exception&) {  // a pointer through a non-object: ignore it here
      }
    }
    return spec;
  }
};

MaterialValues material_of(const nlohmann::json& spec, const db::Parameters& parameters) {
  MaterialValues m;
  m.Y_s0_Pa = number_at(spec, "/target/material/strength/Y_s0_Pa");
  m.G_s0_Pa = number_at(spec, "/target/material/strength/G_s0_Pa");
  m.porosity = number_at(spec, "/target/material/porosity/porosity");
  // Without a template (or bindings), the axes named as the contract's inverse parameters serve.
  const auto axis = [&](const char* name) -> std::optional<double> {
    const auto it = parameters.find(name);
    return it == parameters.end() ? std::nullopt : std::optional<double>(it->second);
  };
  if (!m.Y_s0_Pa) m.Y_s0_Pa = axis("Y_s0_Pa");
  if (!m.G_s0_Pa) m.G_s0_Pa = axis("G_s0_Pa");
  if (!m.porosity) m.porosity = axis("porosity");
  const nlohmann::json::json_pointer eos_ptr("/target/material/eos");
  if (spec.contains(eos_ptr) && spec.at(eos_ptr).is_object()) {
    const auto& eos = spec.at(eos_ptr);
    if (eos.value("type", std::string()) == "tillotson" && eos.contains("material") && eos.at("material").is_string())
      if (const auto* table = solver::find_tillotson_material(eos.at("material").get<std::string>())) {
        m.bulk_modulus_Pa = table->A_Pa;  // Tillotson's A is the bulk modulus at the reference state
        m.solid_density_kg_m3 = table->rho0_kg_m3;
      }
    if (const auto a = number_at(eos, "/A_Pa")) m.bulk_modulus_Pa = a;
    if (const auto rho = number_at(eos, "/rho0_kg_m3")) m.solid_density_kg_m3 = rho;
  }
  return m;
}

}  // namespace

nlohmann::ordered_json QueryRow::columns(const std::vector<std::string>& axis_names) const {
  nlohmann::ordered_json c;
  c["run_id"] = run.id;
  c["scan_id"] = run.scan_id;
  c["phase"] = phase;
  c["rerun_of"] = run.rerun_of ? nlohmann::json(*run.rerun_of) : nlohmann::json();
  c["state"] = db::to_string(run.state);
  c["attempt"] = run.attempt;
  for (const auto& axis : axis_names) {
    const auto it = run.parameters.find(axis);
    c[axis] = it == run.parameters.end() ? nlohmann::json() : nlohmann::json(it->second);
  }
  const auto metric = [&](auto member) -> nlohmann::json {
    return metrics ? number_or_null((*metrics).*member) : nlohmann::json();
  };
  c["delta_v_m_s"] = number_or_null(delta_v_m_s);
  c["delta_v_extrapolated"] = delta_v_extrapolated;
  c["delta_v_inf_m_s"] = metric(&db::MetricsRecord::delta_v_inf_m_s);
  c["delta_v_inf_stderr_m_s"] = metric(&db::MetricsRecord::delta_v_inf_stderr_m_s);
  c["delta_v_end_m_s"] = metric(&db::MetricsRecord::delta_v_m_s);
  c["beta"] = number_or_null(beta);
  c["beta_inf"] = metric(&db::MetricsRecord::beta_inf);
  c["beta_end"] = metric(&db::MetricsRecord::beta);
  c["initial_mass_kg"] = number_or_null(initial_mass_kg);
  c["asteroid_mass_kg"] = metric(&db::MetricsRecord::asteroid_mass_kg);
  c["bulk_density_kg_m3"] = number_or_null(bulk_density_kg_m3);
  c["poisson_ratio"] = number_or_null(poisson_ratio);
  c["poisson_doubtful"] = poisson_doubtful;
  c["strength_class"] = strength_class;
  c["crater_width_m"] = number_or_null(crater_width_m);
  c["crater_width_x_m"] = metric(&db::MetricsRecord::crater_width_x_m);
  c["crater_width_y_m"] = metric(&db::MetricsRecord::crater_width_y_m);
  c["crater_depth_m"] = metric(&db::MetricsRecord::crater_depth_m);
  c["damaged_mass_fraction"] = metric(&db::MetricsRecord::damaged_mass_fraction);
  c["disruption_risk"] = disruption_risk ? nlohmann::json(*disruption_risk) : nlohmann::json();
  c["ejecta_mass_kg"] = metric(&db::MetricsRecord::ejecta_mass_kg);
  c["simulated_time_s"] = metric(&db::MetricsRecord::simulated_time_s);
  c["wall_time_s"] = number_or_null(run.wall_time_s);
  c["success"] = success;
  c["verdict"] = verdict;
  c["run_dir"] = run.run_dir;
  return c;
}

db::CampaignRecord select_campaign(const db::Store& store, const std::string& name) {
  if (name.empty()) return store.only_campaign();
  auto found = store.find_campaign(name);
  if (!found) throw db::NotFoundError(store.path() + ": no campaign named '" + name + "'");
  return *found;
}

std::vector<QueryRow> load_rows(const db::Store& store, const db::CampaignRecord& campaign) {
  const SpecMaker maker(campaign.config);
  // A re-run phase's runs were made from the template with its overrides, so their material is too.
  std::map<std::int64_t, db::PhaseRecord> phase_of_scan;
  std::map<std::int64_t, SpecMaker> rerun_makers;  // by phase id
  {
    std::map<std::int64_t, db::PhaseRecord> phases;
    for (auto& phase : store.phases(campaign.id)) phases.emplace(phase.id, std::move(phase));
    for (const auto& scan : store.scans(campaign.id)) phase_of_scan[scan.id] = phases.at(scan.phase_id);
    for (const auto& [id, phase] : phases)
      if (phase.is_rerun())
        rerun_makers.emplace(id, SpecMaker(apply_overrides(campaign.config, overrides_from_json(*phase.rerun_overrides))));
  }
  std::vector<QueryRow> rows;
  for (auto& run : store.runs(campaign.id)) {
    QueryRow row;
    const SpecMaker* spec_maker = &maker;
    if (const auto it = phase_of_scan.find(run.scan_id); it != phase_of_scan.end()) {
      row.phase = it->second.name;
      row.rerun = it->second.is_rerun();
      if (row.rerun) spec_maker = &rerun_makers.at(it->second.id);
    }
    row.metrics = store.metrics(run.id);
    const auto judgement = judge_run(campaign, run, row.metrics, store.fit(run.id, "delta_v"), store.fit(run.id, "beta"));
    row.material = material_of(spec_maker->spec_for(run.parameters), run.parameters);
    if (row.metrics) {
      const auto& m = *row.metrics;
      row.delta_v_extrapolated = judgement.delta_v.basis == DeltaVBasis::extrapolated;
      row.delta_v_m_s = judgement.delta_v.value;
      row.beta = judgement.beta.value;
      row.beta_extrapolated = judgement.beta.basis == DeltaVBasis::extrapolated;
      row.initial_mass_kg = m.initial_asteroid_mass_kg;
      if (m.crater_width_x_m && m.crater_width_y_m)
        row.crater_width_m = 0.5 * (*m.crater_width_x_m + *m.crater_width_y_m);
      if (m.damaged_mass_fraction) row.disruption_risk = *m.damaged_mass_fraction > disruption_damaged_fraction;
    }
    if (row.material.solid_density_kg_m3 && row.material.porosity)
      row.bulk_density_kg_m3 = *row.material.solid_density_kg_m3 * (1.0 - *row.material.porosity);
    row.poisson_ratio = campaign::poisson_ratio(row.material.bulk_modulus_Pa, row.material.G_s0_Pa);
    row.poisson_doubtful = row.poisson_ratio && poisson_ratio_doubtful(*row.poisson_ratio);
    row.strength_class = campaign::strength_class(row.material.Y_s0_Pa, row.material.G_s0_Pa);
    row.success = judgement.success();
    row.verdict = to_string(judgement.verdict);
    row.run = std::move(run);
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<QueryRow> filter_rows(std::vector<QueryRow> rows, const db::CampaignRecord& campaign,
                                  const QueryOptions& options) {
  if (options.successful_only && (!campaign.target_delta_v_m_s || !campaign.target_tolerance_m_s))
    throw std::invalid_argument("campaign '" + campaign.name + "' has no target window, so no run is 'successful'");
  if (options.mass_kg && !(*options.mass_kg > 0))
    throw std::invalid_argument("--mass must be a positive mass in kg");
  // Column names are checked once, against the columns every row has.
  const QueryRow blank;
  const auto known = blank.columns(campaign.axis_names);
  // Text and yes/no columns (state, phase, success, disruption_risk, ...) would silently match nothing.
  const auto numeric = [&](const std::string& key) {
    const auto& value = known.at(key);
    return (value.is_number() || value.is_null()) && key != "disruption_risk";
  };
  for (const auto& r : options.ranges)
    if (!known.contains(r.column) || !numeric(r.column)) {
      std::string names;
      for (const auto& [key, value] : known.items())
        if (numeric(key)) names += (names.empty() ? "" : ", ") + key;
      const std::string what = known.contains(r.column) ? "column '" + r.column + "' does not hold numbers"
                                                        : "no column '" + r.column + "'";
      throw std::invalid_argument(what + " to constrain with a MIN:MAX range (numeric columns: " + names +
                                  "; runs by state: --state)");
    }
  const bool all_phases = std::find(options.phases.begin(), options.phases.end(), "all") != options.phases.end();
  std::vector<QueryRow> kept;
  for (auto& row : rows) {
    if (options.phases.empty() ? row.rerun
                               : !all_phases && std::find(options.phases.begin(), options.phases.end(), row.phase) ==
                                                    options.phases.end())
      continue;
    if (!options.states.empty() &&
        std::find(options.states.begin(), options.states.end(), row.run.state) == options.states.end())
      continue;
    if (options.successful_only && !row.success) continue;
    if (options.mass_kg) {
      if (!row.initial_mass_kg) continue;
      if (std::abs(*row.initial_mass_kg - *options.mass_kg) > options.mass_fraction * *options.mass_kg) continue;
    }
    const auto columns = row.columns(campaign.axis_names);
    bool ok = true;
    for (const auto& r : options.ranges) {
      const auto& v = columns.at(r.column);
      if (!v.is_number() || !r.range.contains(v.get<double>())) {
        ok = false;
        break;
      }
    }
    if (ok) kept.push_back(std::move(row));
  }
  return kept;
}

std::vector<ColumnSummary> summarize(const std::vector<QueryRow>& rows, const std::vector<std::string>& axis_names) {
  std::vector<std::string> names = axis_names;
  for (const char* extra : {"delta_v_m_s", "beta", "initial_mass_kg", "bulk_density_kg_m3", "poisson_ratio",
                            "crater_width_m", "crater_depth_m", "damaged_mass_fraction"})
    names.emplace_back(extra);
  std::vector<nlohmann::ordered_json> columns;
  columns.reserve(rows.size());
  for (const auto& row : rows) columns.push_back(row.columns(axis_names));
  std::vector<ColumnSummary> out;
  for (const auto& name : names) {
    ColumnSummary s;
    s.column = name;
    double sum = 0.0;
    for (const auto& c : columns) {
      const auto& v = c.at(name);
      if (!v.is_number()) continue;
      const double x = v.get<double>();
      s.min = s.count == 0 ? x : std::min(s.min, x);
      s.max = s.count == 0 ? x : std::max(s.max, x);
      sum += x;
      ++s.count;
    }
    s.mean = s.count ? sum / static_cast<double>(s.count) : 0.0;
    out.push_back(s);
  }
  return out;
}

QueryResult run_query(const db::Store& store, const QueryOptions& options) {
  QueryResult result;
  result.campaign = select_campaign(store, options.campaign);
  if (!options.phases.empty()) {
    std::set<std::string> names;
    std::string listed;
    for (const auto& phase : store.phases(result.campaign.id)) {
      names.insert(phase.name);
      listed += (listed.empty() ? "" : ", ") + phase.name;
    }
    for (const auto& wanted : options.phases)
      if (wanted != "all" && !names.count(wanted))
        throw std::invalid_argument("--phase: campaign '" + result.campaign.name + "' has no phase '" + wanted +
                                    "' (its phases: " + listed + ")");
  }
  result.rows = filter_rows(load_rows(store, result.campaign), result.campaign, options);
  result.ranges = summarize(result.rows, result.campaign.axis_names);
  return result;
}

}  // namespace deflect::campaign
