// Tensile rod / spall: a rod (periodic in y and z, free ends in x) whose halves move apart at
// +-v0 ("tension") or towards each other ("compression"). From the centre plane a tensile (or
// compressive) wave of strain v0 / c_l runs outwards at c_l. Damage must appear only in tension,
// only where the wave has been, and centred on the middle plane; in compression none at all.
// The flaws are drawn from (seed, particle id), so 1 and 2 ranks give the same damage field
// (tests/mpi/solid_tests.cmake compares the snapshots).
#include "deflect/solver/materials/material.hpp"
#include "solid_setup.hpp"

#include <cmath>

namespace deflect::solver::verify {

nlohmann::json run_spall(const ProblemContext& context_in) {
  ProblemContext context = context_in;
  const nlohmann::json defaults = {
      {"problem", "spall"},
      {"resolution", 48},  // particles along the rod
      {"cross_section_particles", 4},
      {"length_m", 1.0},
      {"velocity_m_s", 10.0},
      {"mode", "tension"},
      {"crossing_fraction", 0.3},  // t_end = fraction * L / c_l
      {"material",
       {{"name", "basalt"},
        {"eos", {{"type", "tillotson"}, {"material", "basalt"}}},
        {"strength",
         {{"model", "collins"}, {"Y_s0_Pa", 1e7}, {"Y_d0_Pa", 1e5}, {"G_s0_Pa", 1e10}, {"G_d0_Pa", 1e8}}},
        {"damage",
         {{"model", "weibull"},
          {"k_per_m3", 5e30},
          {"m", 9},
          {"P_min_Pa", -1e6},
          {"P_d_min_Pa", -1e2},
          {"activation", "pseudo_plastic_strain"},
          {"crack_speed_fraction", 0.4}}}}},
      {"numerics", {{"kernel", "cubic_spline"}, {"density", "continuity"}, {"nodes_per_h", 1.5}, {"cfl", 0.25}}}};
  context.config = resolve_config(defaults, context.options);
  const std::string file = config_name(context, "spall");
  ConfigSection top(context.config, file, "");
  top.text("problem", "spall");
  const long n = top.integer("resolution", 48, 8, 4000);
  const long cross = top.integer("cross_section_particles", 4, 3, 64);
  const double length = top.number("length_m", 1.0, 0.0, 1e6, false);
  const double v0 = top.number("velocity_m_s", 10.0, 0.0, 1e4, false);
  const bool tension = top.choice("mode", "tension", {"tension", "compression"}) == "tension";
  const double crossing = top.number("crossing_fraction", 0.3, 0.0, 0.45, false);
  std::vector<Material> materials;
  materials.push_back(material_from_json(top.section("material")));
  const NumericsConfig numerics = numerics_from_json(top.section("numerics"));
  top.finish();
  if (!materials[0].damage) throw ConfigError(file + ": /material/damage: expected a damage model");

  const Material& material = materials[0];
  const double rho0 = material.eos->reference_density();
  const double K = material.eos->bulk_modulus(rho0, 0.0);
  const double G = material.strength ? material.strength->intact_shear_modulus() : 0.0;
  const double c_l = std::sqrt((K + 4.0 * G / 3.0) / rho0);
  const double t_end = crossing * length / c_l;
  const double dx = length / static_cast<double>(n);
  const double xc = 0.5 * length;
  const double sign = tension ? 1.0 : -1.0;

  ParticleStore store;
  std::int64_t id = 0;
  add_lattice(store, id, context, Vec3::Zero(), n, cross, cross, dx, rho0, numerics.nodes_per_h, 0,
              [&](const Vec3& x) { return Vec3(sign * v0 * (x[0] > xc ? 1.0 : -1.0), 0.0, 0.0); });
  BoundaryBox box;
  box.periodic = {false, true, true};
  box.upper = Vec3(length, cross * dx, cross * dx);
  NumericsConfig limited = numerics;
  limited.h_max = std::min(numerics.h_max, 0.99 * cross * dx / Kernel(numerics.kernel).extent());
  Simulation simulation(context.comm, box, limited, std::move(materials), std::move(store));

  nlohmann::json metrics;
  run_and_measure(simulation, t_end, context, metrics);
  const auto& p = simulation.particles();
  const auto& x = p.get<field::Position>();
  const auto& m = p.get<field::Mass>();
  const auto& D = p.get<field::Damage>();
  const auto& h = p.get<field::SmoothingLength>();
  const double kernel_reach = Kernel(numerics.kernel).extent();
  // The wave front after t_end, with a kernel support of slack.
  double local_outside = 0.0, local_h = 0.0;
  for (std::size_t i = 0; i < p.n_owned(); ++i) local_h = std::max(local_h, h[i]);
  const double front = c_l * t_end + kernel_reach * simulation.domain().max(local_h) + v0 * t_end;
  for (std::size_t i = 0; i < p.n_owned(); ++i)
    if (std::abs(x[i][0] - xc) > front) local_outside = std::max(local_outside, D[i]);
  const double total_mass = global_sum(simulation, [&](std::size_t i) { return m[i]; });
  const double damaged_mass = global_sum(simulation, [&](std::size_t i) { return D[i] > 0.5 ? m[i] : 0.0; });
  const double damage_mass = global_sum(simulation, [&](std::size_t i) { return m[i] * D[i]; });
  const double damage_offset = global_sum(simulation, [&](std::size_t i) { return m[i] * D[i] * std::abs(x[i][0] - xc); });
  double local_max = 0.0;
  for (std::size_t i = 0; i < p.n_owned(); ++i) local_max = std::max(local_max, D[i]);
  metrics["problem"] = "spall";
  metrics["mode"] = tension ? "tension" : "compression";
  metrics["resolution"] = n;
  metrics["longitudinal_speed_m_s"] = c_l;
  metrics["wave_strain"] = v0 / c_l;
  metrics["max_damage"] = simulation.domain().max(local_max);
  metrics["damaged_mass_fraction"] = damaged_mass / total_mass;
  metrics["max_damage_beyond_wave_front"] = simulation.domain().max(local_outside);
  metrics["wave_front_distance_m"] = front;
  metrics["damage_mean_distance_from_centre_m"] = damage_mass > 0.0 ? damage_offset / damage_mass : 0.0;
  return metrics;
}

}  // namespace deflect::solver::verify
