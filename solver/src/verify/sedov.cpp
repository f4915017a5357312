// Sedov–Taylor point blast in 3D: energy E deposited at the centre of a uniform cold gas on a
// cubic lattice in a periodic unit box; the shock radius follows R = xi0 (E t^2 / rho)^(1/5).
#include "deflect/solver/analytic.hpp"
#include "problem.hpp"

#include <cmath>

namespace deflect::solver::verify {

nlohmann::json run_sedov(const ProblemContext& context_in) {
  ProblemContext context = context_in;
  const nlohmann::json defaults = {
      {"problem", "sedov"},
      {"resolution", 32},  // lattice points per unit length
      {"t_end_s", 0.0346},  // R_exact = 0.300 m for E = 1 J, rho = 1 kg/m^3, gamma = 5/3
      {"gamma", 5.0 / 3.0},
      {"blast_energy_J", 1.0},
      {"ambient_pressure_Pa", 1e-6},
      {"numerics", {{"kernel", "cubic_spline"}, {"density", "summation"}, {"nodes_per_h", 1.2}, {"cfl", 0.25}}}};
  context.config = resolve_config(defaults, context.options);
  ConfigSection top(context.config, context.options.config_path.empty() ? "<sedov defaults>" : context.options.config_path, "");
  top.text("problem", "sedov");
  const long n = top.integer("resolution", 32, 8, 1000);
  const double t_end = top.number("t_end_s", 0.0346, 0.0, 0.1, false);
  const double gamma = top.number("gamma", 5.0 / 3.0, 1.0, 3.0, false);
  const double energy = top.number("blast_energy_J", 1.0, 0.0, 1e30, false);
  const double p_ambient = top.number("ambient_pressure_Pa", 1e-6, 0.0, 1e30, false);
  const NumericsConfig numerics = numerics_from_json(top.section("numerics"));
  top.finish();
  const double xi0 = analytic::sedov_xi0(gamma);  // refuses an untabulated gamma before any work

  const double rho0 = 1.0;
  const double dx = 1.0 / static_cast<double>(n);
  const double mass = rho0 * dx * dx * dx;
  const double h0 = numerics.nodes_per_h * dx;
  const Kernel kernel(numerics.kernel);
  // The blast energy is spread over the central particles with kernel weights of width h0.
  double weight_sum = 0.0;
  auto lattice_point = [&](long i, long j, long k) {
    return Vec3((i + 0.5) * dx - 0.5, (j + 0.5) * dx - 0.5, (k + 0.5) * dx - 0.5);
  };
  for (long i = 0; i < n; ++i)
    for (long j = 0; j < n; ++j)
      for (long k = 0; k < n; ++k) weight_sum += mass * kernel.value(lattice_point(i, j, k).norm(), h0);

  ParticleStore store;
  const double u_ambient = p_ambient / ((gamma - 1.0) * rho0);
  std::int64_t id = 0;
  for (long i = 0; i < n; ++i)
    for (long j = 0; j < n; ++j)
      for (long k = 0; k < n; ++k) {
        const Vec3 x = lattice_point(i, j, k);
        const double u = u_ambient + energy * kernel.value(x.norm(), h0) / weight_sum;
        add_owned_share(store, id++, {x, Vec3::Zero(), mass, rho0, u, h0, 0}, context.rank, context.size);
      }

  BoundaryBox box;
  box.periodic = {true, true, true};
  box.lower = Vec3::Constant(-0.5);
  box.upper = Vec3::Constant(0.5);
  std::vector<Material> materials;
  materials.push_back({"gas", std::make_unique<IdealGasEos>(gamma)});
  Simulation simulation(context.comm, box, numerics, std::move(materials), std::move(store));

  nlohmann::json metrics;
  run_and_measure(simulation, t_end, context, metrics);

  // Shock radius: the radius outside the density peak where the smeared front has fallen half-way
  // from the peak back to ambient (for a jump smoothed by a symmetric kernel that is the jump's
  // position; the Sedov spike behind the jump biases it outward, and the bias falls as 1/n).
  // The radius of the peak itself, biased inward, is reported beside it.
  const int bins = static_cast<int>(2 * n);
  const double r_max = 0.5;
  const auto& x = simulation.particles().get<field::Position>();
  const auto& rho = simulation.particles().get<field::Density>();
  const auto profile = binned_volume_mean(
      simulation, [&](std::size_t i) { return x[i].norm(); }, [&](std::size_t i) { return rho[i]; }, 0.0, r_max, bins);
  int peak = 0;
  for (int b = 0; b < bins; ++b)
    if (std::isfinite(profile[b]) && (!std::isfinite(profile[peak]) || profile[b] > profile[peak])) peak = b;
  const double bin_width = r_max / bins;
  double shock_radius = (peak + 0.5) * bin_width;
  if (peak > 0 && peak + 1 < bins && std::isfinite(profile[peak - 1]) && std::isfinite(profile[peak + 1])) {
    const double curvature = profile[peak - 1] - 2.0 * profile[peak] + profile[peak + 1];
    if (curvature < 0.0) shock_radius += 0.5 * bin_width * (profile[peak - 1] - profile[peak + 1]) / curvature;
  }
  const double half = 0.5 * (profile[peak] + rho0);
  double half_height_radius = (peak + 0.5) * bin_width;
  for (int b = peak; b + 1 < bins; ++b) {
    if (std::isfinite(profile[b + 1]) && profile[b + 1] < half) {
      const double r0 = (b + 0.5) * bin_width;
      half_height_radius = r0 + bin_width * (profile[b] - half) / (profile[b] - profile[b + 1]);
      break;
    }
  }
  const double exact_radius = xi0 * std::pow(energy * simulation.time() * simulation.time() / rho0, 0.2);
  metrics["problem"] = "sedov";
  metrics["resolution"] = n;
  metrics["shock_radius"] = half_height_radius;
  metrics["shock_radius_exact"] = exact_radius;
  metrics["shock_radius_rel_error"] = (half_height_radius - exact_radius) / exact_radius;
  metrics["peak_density_radius"] = shock_radius;
  metrics["peak_density_radius_rel_error"] = (shock_radius - exact_radius) / exact_radius;
  metrics["peak_density"] = profile[peak];
  std::vector<double> profile_out;
  for (const double value : profile) profile_out.push_back(std::isfinite(value) ? value : 0.0);
  metrics["radial_density_profile"] = profile_out;
  metrics["radial_bin_width"] = bin_width;
  metrics["peak_density_exact"] = rho0 * (gamma + 1.0) / (gamma - 1.0);
  return metrics;
}

}  // namespace deflect::solver::verify
