// Uniaxial compaction of a porous column (periodic in y and z, free ends in x) under the
// homogeneous velocity v_x = -e (x - L/2). Until the release waves from the free ends arrive, the
// particles of the central probe are compressed uniformly: their geometric strain is
// eps = ln(sum |x - L/2| / sum |x0 - L/2|) over the probe, and their distension must follow the
// strain-alpha curve alpha(eps) through the elastic, exponential and power-law regimes.
// Bounded: the largest |alpha_i - alpha(eps)| over every step, and the final strain reached.
#include "deflect/solver/materials/material.hpp"
#include "solid_setup.hpp"

#include <cmath>

namespace deflect::solver::verify {

nlohmann::json run_compaction(const ProblemContext& context_in) {
  ProblemContext context = context_in;
  const nlohmann::json defaults = {
      {"problem", "compaction"},
      {"resolution", 60},  // particles along the column
      {"cross_section_particles", 5},
      {"length_m", 1.0},
      {"probe_half_length_fraction", 0.15},
      {"final_strain", -0.3},
      {"material",
       {{"name", "porous basalt"},
        {"eos", {{"type", "tillotson"}, {"material", "basalt"}}},
        {"porosity", {{"model", "strain_alpha"}, {"porosity", 0.2}, {"eps_e", -1.88e-4}, {"kappa", 0.9}}}}},
      {"numerics", {{"kernel", "cubic_spline"}, {"density", "continuity"}, {"nodes_per_h", 1.5}, {"cfl", 0.25}}}};
  context.config = resolve_config(defaults, context.options);
  const std::string file = config_name(context, "compaction");
  ConfigSection top(context.config, file, "");
  top.text("problem", "compaction");
  const long n = top.integer("resolution", 60, 8, 4000);
  const long cross = top.integer("cross_section_particles", 5, 3, 64);
  const double length = top.number("length_m", 1.0, 0.0, 1e6, false);
  const double probe = top.number("probe_half_length_fraction", 0.15, 0.0, 0.4, false);
  const double final_strain = top.number("final_strain", -0.3, -2.0, 0.0, false);
  std::vector<Material> materials;
  materials.push_back(material_from_json(top.section("material")));
  const NumericsConfig numerics = numerics_from_json(top.section("numerics"));
  top.finish();
  if (!materials[0].porosity) throw ConfigError(file + ": /material/porosity: expected a porosity model");

  const Material& material = materials[0];
  const auto curve = material.porosity->parameters();
  const double rho0 = material.initial_density();  // bulk: rho_s0 / alpha0
  const double c_s = material.eos->reference_sound_speed();
  // The release waves travel at >= c_s into material that moves towards the centre; 0.5 of the
  // static arrival time keeps the probe clear of them.
  const double t_end = 0.5 * (0.5 - probe) * length / c_s;
  const double rate = -std::expm1(final_strain) / t_end;  // 1 - e^eps = rate t_end
  const double dx = length / static_cast<double>(n);
  const double xc = 0.5 * length;

  ParticleStore store;
  std::int64_t id = 0;
  add_lattice(store, id, context, Vec3::Zero(), n, cross, cross, dx, rho0, numerics.nodes_per_h, 0,
              [&](const Vec3& x) { return Vec3(-rate * (x[0] - xc), 0.0, 0.0); });
  const long per_slab = cross * cross;
  auto initial_x = [&](std::int64_t gid) { return (static_cast<double>(gid / per_slab) + 0.5) * dx; };
  auto& store_alpha = store.get<field::Distension>();
  for (std::size_t i = 0; i < store.n_owned(); ++i) store_alpha[i] = material.initial_distension();
  BoundaryBox box;
  box.periodic = {false, true, true};
  box.upper = Vec3(length, cross * dx, cross * dx);
  NumericsConfig limited = numerics;
  limited.h_max = std::min(numerics.h_max, 0.99 * cross * dx / Kernel(numerics.kernel).extent());
  Simulation simulation(context.comm, box, limited, std::move(materials), std::move(store));

  double worst = 0.0, last_strain = 0.0, last_alpha = 0.0;
  auto measure = [&](const Simulation& s) {
    const auto& p = s.particles();
    const auto& x = p.get<field::Position>();
    const auto& gid = p.get<field::GlobalId>();
    const auto& alpha = p.get<field::Distension>();
    double now = 0, then = 0, count = 0, alpha_sum = 0;
    for (std::size_t i = 0; i < p.n_owned(); ++i) {
      const double x0 = initial_x(gid[i]);
      if (std::abs(x0 - xc) > probe * length) continue;
      now += std::abs(x[i][0] - xc);
      then += std::abs(x0 - xc);
      count += 1;
      alpha_sum += alpha[i];
    }
    const double strain = std::log(s.domain().sum(now) / s.domain().sum(then));
    const double expected = strain_alpha_distension(curve, strain);
    double local_worst = 0.0;
    for (std::size_t i = 0; i < p.n_owned(); ++i) {
      if (std::abs(initial_x(gid[i]) - xc) > probe * length) continue;
      local_worst = std::max(local_worst, std::abs(alpha[i] - expected));
    }
    worst = std::max(worst, s.domain().max(local_worst));
    last_strain = strain;
    last_alpha = s.domain().sum(alpha_sum) / s.domain().sum(count);
  };
  nlohmann::json metrics;
  run_and_measure(simulation, t_end, context, metrics, measure);
  metrics["problem"] = "compaction";
  metrics["resolution"] = n;
  metrics["alpha0"] = curve.alpha0();
  metrics["eps_x"] = curve.eps_x;
  metrics["eps_c"] = curve.eps_c();
  metrics["final_strain_measured"] = last_strain;
  metrics["final_alpha_mean"] = last_alpha;
  metrics["final_alpha_expected"] = strain_alpha_distension(curve, last_strain);
  metrics["alpha_max_abs_error"] = worst;
  return metrics;
}

}  // namespace deflect::solver::verify
