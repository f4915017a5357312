#include "deflect/solver/impact/diagnostics.hpp"

#include "deflect/solver/domain.hpp"

#include <cmath>
#include <stdexcept>

namespace deflect::solver::impact {

namespace {
nlohmann::json number_or_null(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }
}  // namespace

ImpactDiagnostics::ImpactDiagnostics(ImpactSetup setup, MPI_Comm comm)
    : setup_(std::move(setup)),
      comm_(comm),
      ejecta_(setup_.geometry.surface, setup_.geometry.properties.centroid, setup_.problem.ejecta) {
  const double spacing = setup_.problem.resolution.spacing_at_impact_m;
  const CraterConfig& crater = setup_.problem.crater;
  fit_radius_ = crater.fit_radius_m > 0 ? crater.fit_radius_m : 20.0 * spacing;
  cell_ = crater.cell_size_m > 0 ? crater.cell_size_m : spacing;
  depth_threshold_ = crater.depth_threshold_m > 0 ? crater.depth_threshold_m : 0.5 * spacing;
  frame_ = impact::crater_frame(*setup_.geometry.surface, setup_.geometry.impact_point, -setup_.geometry.inward_normal,
                                fit_radius_);
}

void ImpactDiagnostics::initialise(const ParticleStore& initial) {
  const auto& m = initial.get<field::Mass>();
  const auto& rho = initial.get<field::Density>();
  const auto& material = initial.get<field::MaterialId>();
  double local[2] = {0, 0};
  for (std::size_t i = 0; i < initial.n_owned(); ++i) {
    if (material[i] != setup_.problem.target_material_id) continue;
    local[0] += m[i];
    local[1] += m[i] * rho[i];
  }
  global_sum(comm_, local);
  initial_target_mass_ = local[0];
  initial_target_density_ = local[0] > 0 ? local[1] / local[0] : 0.0;
  initialised_ = true;  // height_map() needs the density threshold
  initial_map_ = height_map(initial);
}

HeightMap ImpactDiagnostics::height_map(const ParticleStore& store) const {
  HeightMap map(fit_radius_, cell_);
  const auto& x = store.get<field::Position>();
  const auto& v = store.get<field::Velocity>();
  const auto& rho = store.get<field::Density>();
  const auto& material = store.get<field::MaterialId>();
  const double threshold = setup_.problem.crater.density_fraction * initial_target_density_;
  const MeshQuery& surface = *setup_.geometry.surface;
  for (std::size_t i = 0; i < store.n_owned(); ++i) {
    if (material[i] != setup_.problem.target_material_id || rho[i] < threshold) continue;
    const Vec3 local = frame_.local(x[i]);
    if (std::abs(local.x()) > map.radius || std::abs(local.y()) > map.radius || local.norm() > 2.0 * map.radius) continue;
    // Material in flight does not bound the crater: ejecta, or anything clearly above the original surface.
    if (ejecta_.is_ejecta(x[i], v[i])) continue;
    if (!surface.inside(x[i]) && !surface.any_within(x[i], setup_.problem.ejecta.min_height_m)) continue;
    map.add(local);
  }
  global_max(comm_, map.top);
  return map;
}

std::vector<std::int64_t> ImpactDiagnostics::ejecta_flags(const ParticleStore& store) const {
  const auto& x = store.get<field::Position>();
  const auto& v = store.get<field::Velocity>();
  std::vector<std::int64_t> flags(store.n_owned());
  for (std::size_t i = 0; i < store.n_owned(); ++i) flags[i] = ejecta_.is_ejecta(x[i], v[i]) ? 1 : 0;
  return flags;
}

ImpactSample ImpactDiagnostics::sample(const ParticleStore& store) const {
  const MomentumBudget local =
      local_budget(store, ejecta_, setup_.problem.target_material_id, setup_.problem.damage_threshold);
  std::vector<double> reduced = local.pack();
  global_sum(comm_, reduced);
  ImpactSample s;
  s.budget = MomentumBudget::unpack(reduced);
  const ImpactGeometry& g = setup_.geometry;
  s.delta_v_m_s = delta_v_along(s.budget, g.orbital_direction);
  s.beta = rivkin_beta(s.budget.asteroid_mass, setup_.impactor.mass_kg, s.delta_v_m_s, g.impactor_velocity,
                       g.inward_normal, g.recoil_offset, g.orbital_direction);
  s.damaged_mass_fraction = s.budget.target_mass > 0 ? s.budget.damaged_target_mass / s.budget.target_mass : 0.0;
  return s;
}

std::vector<output::HistoryWriter::Column> ImpactDiagnostics::history_columns() {
  return {{"delta_v", "m/s"},
          {"beta", "1"},
          {"asteroid_mass", "kg"},
          {"ejecta_mass", "kg"},
          {"damaged_mass_fraction", "1"},
          {"total_energy", "J"},
          {"kinetic_energy", "J"},
          {"internal_energy", "J"},
          {"ejecta_momentum_x", "kg m/s"},
          {"ejecta_momentum_y", "kg m/s"},
          {"ejecta_momentum_z", "kg m/s"},
          {"ejecta_momentum_o", "kg m/s"},
          {"asteroid_momentum_o", "kg m/s"},
          {"momentum_x", "kg m/s"},
          {"momentum_y", "kg m/s"},
          {"momentum_z", "kg m/s"},
          {"impactor_mass_in_ejecta", "kg"},
          {"total_mass", "kg"}};
}

std::vector<double> ImpactDiagnostics::history_row(const ImpactSample& s) const {
  const MomentumBudget& b = s.budget;
  const Vec3& o = setup_.geometry.orbital_direction;
  return {s.delta_v_m_s,
          s.beta,
          b.asteroid_mass,
          b.ejecta_mass,
          s.damaged_mass_fraction,
          b.kinetic_energy + b.internal_energy,
          b.kinetic_energy,
          b.internal_energy,
          b.ejecta_momentum.x(),
          b.ejecta_momentum.y(),
          b.ejecta_momentum.z(),
          b.ejecta_momentum.dot(o),
          b.asteroid_momentum.dot(o),
          b.total_momentum.x(),
          b.total_momentum.y(),
          b.total_momentum.z(),
          b.impactor_mass_in_ejecta,
          b.total_mass};
}

CraterFit ImpactDiagnostics::crater(const ParticleStore& store) const {
  if (!initialised_) throw std::logic_error("ImpactDiagnostics::crater before initialise()");
  return fit_crater(initial_map_, height_map(store), depth_threshold_);
}

nlohmann::json ImpactDiagnostics::final_metrics(const ParticleStore& store, double time_s) const {
  const ImpactSample s = sample(store);
  nlohmann::json metrics = {{"delta_v_m_s", number_or_null(s.delta_v_m_s)},
                            {"beta", number_or_null(s.beta)},
                            {"asteroid_mass_kg", s.budget.asteroid_mass},
                            {"initial_asteroid_mass_kg", number_or_null(initialised_ ? initial_target_mass_ : NAN)},
                            {"ejecta_mass_kg", s.budget.ejecta_mass},
                            {"damaged_mass_fraction", s.damaged_mass_fraction},
                            {"crater_width_x_m", nullptr},
                            {"crater_width_y_m", nullptr},
                            {"crater_depth_m", nullptr},
                            {"crater_diameter_m", nullptr},
                            {"simulated_time_s", time_s}};
  if (initialised_) {
    const CraterFit fit = crater(store);
    if (fit.ok) {
      metrics["crater_width_x_m"] = fit.width_x_m;
      metrics["crater_width_y_m"] = fit.width_y_m;
      metrics["crater_depth_m"] = fit.depth_m;
      metrics["crater_diameter_m"] = fit.diameter_m;
    } else {
      metrics["crater_note"] = fit.reason;
    }
  }
  return metrics;
}

}  // namespace deflect::solver::impact
