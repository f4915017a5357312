// Sod (1978) shock tube in a periodic 3D box: x in [-0.5, 1.5) holds two copies of the tube
// (the periodic wrap makes a second, mirrored interface at x = 1.5), so the window x in [0, 1]
// sees only the waves of the interface at x = 0.5 until t = 0.2. Equal-mass particles: the
// right state's lattice is twice as coarse, so the density ratio 8 is exact at t = 0.
#include "deflect/solver/analytic.hpp"
#include "problem.hpp"

#include <cmath>

namespace deflect::solver::verify {

// Default nodes_per_h = 1.6 (~147 neighbours): at 1.2 (~57) the zeroth-order SPH gradient error
// in the disordered post-shock and rarefied regions dominates and L1(rho) stalls near 0.033 at
// n = 50 and 100; at 1.6 it converges at first order (0.0147 -> 0.0079).
nlohmann::json run_sod(const ProblemContext& context_in) {
  ProblemContext context = context_in;
  const nlohmann::json defaults = {
      {"problem", "sod"},
      {"resolution", 100},  // left-state particles per unit length
      {"t_end_s", 0.2},
      {"gamma", 1.4},
      {"numerics", {{"kernel", "cubic_spline"}, {"density", "summation"}, {"nodes_per_h", 1.6}, {"cfl", 0.25}}}};
  context.config = resolve_config(defaults, context.options);
  ConfigSection top(context.config, context.options.config_path.empty() ? "<sod defaults>" : context.options.config_path, "");
  top.text("problem", "sod");
  const long n = top.integer("resolution", 100, 8, 4000);
  const double t_end = top.number("t_end_s", 0.2, 0.0, 0.2, false);
  const double gamma = top.number("gamma", 1.4, 1.0, 3.0, false);
  const long top_cross = top.integer("cross_section_particles", 4, 3, 64);
  const bool equal_spacing = top.boolean("equal_spacing", false);  // same lattice, masses 1 : 1/8
  const NumericsConfig numerics = numerics_from_json(top.section("numerics"));

  const double p_left = top.number("left_pressure_Pa", 1.0, 0.0, 1e30, false);
  const double p_right = top.number("right_pressure_Pa", 0.1, 0.0, 1e30, false);
  top.finish();
  // Densities are fixed by the equal-mass lattices (1 and 1/8); pressures may be changed.
  const analytic::GasState left{1.0, 0.0, p_left}, right{0.125, 0.0, p_right};
  const double dx = 1.0 / static_cast<double>(n);
  const int cross = static_cast<int>(top_cross);  // right-state particles across the box
  const double width = cross * 2.0 * dx;

  ParticleStore store;
  std::int64_t id = 0;
  auto add_block = [&](double x0, double x1, double spacing, const analytic::GasState& s) {
    const double particle_mass = s.density * spacing * spacing * spacing;
    const long nx = std::lround((x1 - x0) / spacing);
    const long ny = std::lround(width / spacing);
    for (long i = 0; i < nx; ++i)
      for (long j = 0; j < ny; ++j)
        for (long k = 0; k < ny; ++k) {
          ParticleSeed seed{Vec3(x0 + (i + 0.5) * spacing, (j + 0.5) * spacing, (k + 0.5) * spacing), Vec3::Zero(),
                            particle_mass, s.density, s.pressure / ((gamma - 1.0) * s.density),
                            numerics.nodes_per_h * spacing, 0};
          add_owned_share(store, id++, seed, context.rank, context.size);
        }
  };
  add_block(-0.5, 0.5, dx, left);
  add_block(0.5, 1.5, equal_spacing ? dx : 2.0 * dx, right);

  BoundaryBox box;
  box.periodic = {true, true, true};
  box.lower = Vec3(-0.5, 0.0, 0.0);
  box.upper = Vec3(1.5, width, width);
  NumericsConfig limited = numerics;
  // One periodic image per side must cover the kernel: support < box width.
  limited.h_max = std::min(numerics.h_max, 0.99 * width / Kernel(numerics.kernel).extent());
  std::vector<Material> materials;
  materials.push_back({"gas", std::make_unique<IdealGasEos>(gamma)});
  Simulation simulation(context.comm, box, limited, std::move(materials), std::move(store));

  nlohmann::json metrics;
  run_and_measure(simulation, t_end, context, metrics);

  const analytic::RiemannSolution exact(left, right, gamma);
  const double t = simulation.time();
  const auto& s = simulation.particles();
  const auto& x = s.get<field::Position>();
  const auto& v = s.get<field::Velocity>();
  const auto& rho = s.get<field::Density>();
  const auto& P = s.get<field::Pressure>();
  const auto& m = s.get<field::Mass>();
  // L1 norms as integrals over the window [0, 1] of |numerical - exact| dx, with each particle's
  // volume m/rho divided by the cross-section as its dx.
  std::vector<double> local(4, 0.0);
  for (std::size_t i = 0; i < s.n_owned(); ++i) {
    if (x[i][0] < 0.0 || x[i][0] > 1.0) continue;
    const auto e = exact.sample((x[i][0] - 0.5) / t);
    const double length = m[i] / rho[i] / (width * width);
    local[0] += length * std::abs(rho[i] - e.density);
    local[1] += length * std::abs(P[i] - e.pressure);
    local[2] += length * std::abs(v[i][0] - e.velocity);
    local[3] += length;
  }
  const auto global = simulation.domain().sum(local);
  const auto profile = binned_volume_mean(
      simulation, [&](std::size_t i) { return x[i][0]; }, [&](std::size_t i) { return rho[i]; }, 0.0, 1.0, 50);
  std::vector<double> exact_profile;
  for (int b = 0; b < 50; ++b) exact_profile.push_back(exact.sample(((b + 0.5) / 50.0 - 0.5) / t).density);
  metrics["density_profile"] = profile;
  metrics["density_profile_exact"] = exact_profile;
  metrics["problem"] = "sod";
  metrics["resolution"] = n;
  metrics["l1_density"] = global[0];
  metrics["l1_pressure"] = global[1];
  metrics["l1_velocity"] = global[2];
  metrics["window_length_measured"] = global[3];
  metrics["exact_star_pressure"] = exact.star_pressure();
  metrics["exact_star_velocity"] = exact.star_velocity();
  return metrics;
}

}  // namespace deflect::solver::verify
