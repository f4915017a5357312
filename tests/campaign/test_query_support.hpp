#pragma once
// A small campaign in a database, with hand-picked outputs, for the query/analyze/status tests.
#include "deflect/db/store.hpp"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

namespace deflect::campaign::test {

/// Axes Y_s0_Pa, G_s0_Pa, porosity; the run template's target is SiO2 (Tillotson) and the
/// bindings write the axes into /target/material/...; target ΔV −1.972 ± 0.07 cm/s.
inline db::CampaignRecord query_test_campaign() {
  db::CampaignRecord c;
  c.name = "query-test";
  c.seed = 1;
  c.axis_names = {"Y_s0_Pa", "G_s0_Pa", "porosity"};
  c.target_delta_v_m_s = -0.01972;
  c.target_tolerance_m_s = 0.0007;
  c.config = nlohmann::json::parse(R"({
    "campaign": {
      "bindings": [
        {"axis": "Y_s0_Pa", "pointer": "/target/material/strength/Y_s0_Pa"},
        {"axis": "G_s0_Pa", "pointer": "/target/material/strength/G_s0_Pa"},
        {"axis": "porosity", "pointer": "/target/material/porosity/porosity"}],
      "phases": [{"name": "p", "axes": {"Y_s0_Pa": {"min": 1e3, "max": 1e8, "scale": "log"},
                                        "G_s0_Pa": {"min": 1e7, "max": 1e11, "scale": "log"},
                                        "porosity": {"min": 0.05, "max": 0.7, "scale": "linear"}}}]},
    "target": {"material": {"name": "asteroid", "eos": {"type": "tillotson", "material": "sio2"},
                            "strength": {"model": "collins", "Y_s0_Pa": 0, "G_s0_Pa": 0},
                            "porosity": {"model": "strain_alpha", "porosity": 0}}}
  })");
  return c;
}

struct RunOutputs {
  double Y_s0_Pa, G_s0_Pa, porosity;
  db::RunState state;
  double delta_v_inf_m_s;
  double initial_mass_kg;
  double crater_width_m;
  double damaged_fraction;
  double wall_s;
  bool fits_trustworthy = true;  // the stored delta_v and beta fits (outcome.hpp's rule reads them)
  std::optional<double> delta_v_end_m_s = std::nullopt;  // default 0.9 ΔV∞
};

/// Adds one scan with the given runs (each ended, or left in the given open state).
inline std::int64_t add_query_runs(db::Store& store, std::int64_t campaign_id, int scan_index,
                                   const std::vector<RunOutputs>& runs) {
  std::int64_t phase_id = 0;
  const auto phases = store.phases(campaign_id);
  if (phases.empty()) {
    db::PhaseRecord p;
    p.campaign_id = campaign_id;
    p.name = "p";
    p.planned_runs = 12;
    phase_id = store.add_phase(p);
  } else {
    phase_id = phases.front().id;
  }
  db::ScanRecord s;
  s.campaign_id = campaign_id;
  s.phase_id = phase_id;
  s.index = scan_index;
  s.kind = scan_index == 0 ? "random" : "surrogate";
  const auto scan_id = store.add_scan(s);
  for (const auto& r : runs) {
    db::RunRecord run;
    run.campaign_id = campaign_id;
    run.scan_id = scan_id;
    run.parameters = {{"Y_s0_Pa", r.Y_s0_Pa}, {"G_s0_Pa", r.G_s0_Pa}, {"porosity", r.porosity}};
    const auto id = store.add_run(run);
    if (r.state == db::RunState::planned) continue;
    store.mark_submitted(id, db::JobInfo{}, "runs/" + std::to_string(id));
    if (r.state == db::RunState::submitted) continue;
    store.mark_running(id, db::JobInfo{});
    if (r.state == db::RunState::running) continue;
    db::RunOutcome outcome;
    outcome.state = r.state;
    outcome.reason = r.state == db::RunState::finished ? "" : "test";
    outcome.wall_time_s = r.wall_s;
    db::MetricsRecord m;
    m.status = "finished";
    m.delta_v_m_s = r.delta_v_end_m_s.value_or(0.9 * r.delta_v_inf_m_s);
    m.delta_v_inf_m_s = r.delta_v_inf_m_s;
    m.delta_v_inf_stderr_m_s = 1e-5;
    m.beta = 2.0;
    m.beta_inf = 2.0 + 100.0 * r.porosity;
    m.initial_asteroid_mass_kg = r.initial_mass_kg;
    m.crater_width_x_m = r.crater_width_m - 1.0;
    m.crater_width_y_m = r.crater_width_m + 1.0;
    m.crater_depth_m = 0.2 * r.crater_width_m;
    m.damaged_mass_fraction = r.damaged_fraction;
    for (const char* quantity : {"delta_v", "beta"}) {
      db::FitRecord fit;
      fit.quantity = quantity;
      fit.model = "exponential";
      fit.coefficients = {quantity == std::string("beta") ? *m.beta_inf : r.delta_v_inf_m_s, 10.0, 0.0};
      fit.asymptote = fit.coefficients[0];
      fit.asymptote_stderr = 1e-5;
      fit.trustworthy = r.fits_trustworthy;
      if (!r.fits_trustworthy) fit.problems = {"test: not trustworthy"};
      fit.point_count = 20;
      fit.t_max_s = 0.1;
      outcome.fits.push_back(fit);
    }
    outcome.metrics = m;
    store.finish_run(id, outcome);
  }
  return scan_id;
}

}  // namespace deflect::campaign::test
