// Longitudinal elastic wave: a standing wave v_x = v0 sin(2 pi x / L) in a periodic box (uniaxial
// strain, so the speed is the longitudinal c_l = sqrt((K + 4G/3)/rho), not the thin-bar sqrt(E/rho)).
// The mode amplitude a(t) = sum m v_x sin(kx) / sum m sin^2(kx) follows v0 cos(2 pi t / T) with
// T = L / c_l; the measured period is the time between the first and third zero crossing of a(t).
// Default nodes_per_h = 1.5 (~110 neighbours): at 1.2 (~57) the lattice sum of r (x) grad W is
// ~3% short of the identity, the uncorrected force with it, and the wave runs ~2% slow at any
// resolution (measured: -2.1% at n = 32, -1.8% at 48); at 1.5: -0.5% at 32, +0.2% at 48.
#include "deflect/solver/materials/material.hpp"
#include "solid_setup.hpp"

#include <cmath>
#include <numbers>
#include <vector>

namespace deflect::solver::verify {

nlohmann::json run_elastic_wave(const ProblemContext& context_in) {
  ProblemContext context = context_in;
  const nlohmann::json defaults = {
      {"problem", "elastic_wave"},
      {"resolution", 32},  // particles along the wavelength
      {"cross_section_particles", 6},
      {"length_m", 1.0},
      {"velocity_amplitude_m_s", 0.05},
      {"periods", 1.3},
      {"material",
       {{"name", "basalt"},
        {"eos", {{"type", "tillotson"}, {"material", "basalt"}}},
        {"strength", {{"model", "von_mises"}, {"Y_Pa", 1e12}, {"G_Pa", 1.5e10}}}}},
      {"numerics", {{"kernel", "cubic_spline"}, {"density", "continuity"}, {"nodes_per_h", 1.5}, {"cfl", 0.25}}}};
  context.config = resolve_config(defaults, context.options);
  const std::string file = config_name(context, "elastic_wave");
  ConfigSection top(context.config, file, "");
  top.text("problem", "elastic_wave");
  const long n = top.integer("resolution", 32, 8, 4000);
  const long cross = top.integer("cross_section_particles", 6, 3, 64);
  const double length = top.number("length_m", 1.0, 0.0, 1e6, false);
  const double v0 = top.number("velocity_amplitude_m_s", 0.05, 0.0, 1e3, false);
  const double periods = top.number("periods", 1.3, 1.0, 10.0);
  std::vector<Material> materials;
  materials.push_back(material_from_json(top.section("material")));
  const NumericsConfig numerics = numerics_from_json(top.section("numerics"));
  top.finish();
  const Material& material = materials[0];
  if (!material.strength) throw ConfigError(file + ": /material/strength: expected a strength model (the wave needs G)");

  const double rho0 = material.eos->reference_density();
  const double K = material.eos->bulk_modulus(rho0, 0.0);
  const double G = material.strength ? material.strength->intact_shear_modulus() : 0.0;
  const double c_l = std::sqrt((K + 4.0 * G / 3.0) / rho0);
  const double period = length / c_l;
  const double dx = length / static_cast<double>(n);
  const double k_wave = 2.0 * std::numbers::pi / length;

  ParticleStore store;
  std::int64_t id = 0;
  add_lattice(store, id, context, Vec3::Zero(), n, cross, cross, dx, rho0, numerics.nodes_per_h, 0,
              [&](const Vec3& x) { return Vec3(v0 * std::sin(k_wave * x[0]), 0.0, 0.0); });
  BoundaryBox box;
  box.periodic = {true, true, true};
  box.upper = Vec3(length, cross * dx, cross * dx);
  NumericsConfig limited = numerics;
  limited.h_max = std::min(numerics.h_max, 0.99 * cross * dx / Kernel(numerics.kernel).extent());
  Simulation simulation(context.comm, box, limited, std::move(materials), std::move(store));

  auto mode_amplitude = [&](const Simulation& s) {
    const auto& p = s.particles();
    const auto& x = p.get<field::Position>();
    const auto& v = p.get<field::Velocity>();
    const auto& m = p.get<field::Mass>();
    const double num = global_sum(s, [&](std::size_t i) { return m[i] * v[i][0] * std::sin(k_wave * x[i][0]); });
    const double den = global_sum(s, [&](std::size_t i) { return m[i] * std::pow(std::sin(k_wave * x[i][0]), 2); });
    return num / den;
  };
  std::vector<double> crossings;
  double t_previous = 0.0, a_previous = v0;
  double a_min = v0;
  nlohmann::json metrics;
  run_and_measure(simulation, periods * period, context, metrics, [&](const Simulation& s) {
    const double a = mode_amplitude(s);
    if ((a < 0.0) != (a_previous < 0.0)) {
      crossings.push_back(t_previous + (s.time() - t_previous) * a_previous / (a_previous - a));
    }
    a_min = std::min(a_min, a);
    t_previous = s.time();
    a_previous = a;
  });
  const double measured_period = crossings.size() >= 3 ? crossings[2] - crossings[0] : std::nan("");
  metrics["problem"] = "elastic_wave";
  metrics["resolution"] = n;
  metrics["bulk_modulus_Pa"] = K;
  metrics["shear_modulus_Pa"] = G;
  metrics["wave_speed_expected_m_s"] = c_l;
  metrics["wave_speed_measured_m_s"] = length / measured_period;
  metrics["period_expected_s"] = period;
  metrics["period_measured_s"] = measured_period;
  metrics["wave_speed_rel_error"] = (length / measured_period - c_l) / c_l;
  // After half a period the mode is at -v0 ideally; the ratio shows the (viscous) damping.
  metrics["half_period_amplitude_ratio"] = -a_min / v0;
  metrics["zero_crossings"] = crossings.size();
  return metrics;
}

}  // namespace deflect::solver::verify
