// Plastic yield under homogeneous pure shear: a free cube is given v = (e x, -e y, 0) about its
// centre. Until the surfaces' release waves arrive (after (1/2 - r_probe) L / c_l), the particles
// near the centre see the exact linear field, so the Jaumann rate gives S_xx = -S_yy = 2 G e t and
// sqrt(3 J2) = 2 sqrt(3) G e t until it reaches Y; the radial return must then hold it at Y.
// Bounded: the elastic slope at t_end/6 and the saturated sqrt(3 J2) / Y_i at t_end (= 3x the yield
// time), Y_i each particle's yield stress; final_von_mises_rel_error compares the mean with Y(P = 0).
#include "deflect/solver/materials/material.hpp"
#include "solid/solid.hpp"
#include "solid_setup.hpp"

#include <cmath>

namespace deflect::solver::verify {

nlohmann::json run_plastic_yield(const ProblemContext& context_in) {
  ProblemContext context = context_in;
  const nlohmann::json defaults = {
      {"problem", "plastic_yield"},
      {"resolution", 16},  // particles along the cube's side
      {"side_m", 1.0},
      {"probe_radius_fraction", 0.2},
      {"yield_times", 3.0},  // t_end / time to reach yield
      {"material",
       {{"name", "basalt"},
        {"eos", {{"type", "tillotson"}, {"material", "basalt"}}},
        {"strength", {{"model", "von_mises"}, {"Y_Pa", 1e8}, {"G_Pa", 1.5e10}}}}},
      {"numerics", {{"kernel", "cubic_spline"}, {"density", "continuity"}, {"nodes_per_h", 1.5}, {"cfl", 0.25}}}};
  context.config = resolve_config(defaults, context.options);
  const std::string file = config_name(context, "plastic_yield");
  ConfigSection top(context.config, file, "");
  top.text("problem", "plastic_yield");
  const long n = top.integer("resolution", 16, 8, 400);
  const double side = top.number("side_m", 1.0, 0.0, 1e6, false);
  const double probe = top.number("probe_radius_fraction", 0.2, 0.0, 0.4, false);
  const double yield_times = top.number("yield_times", 3.0, 1.0, 100.0, false);
  std::vector<Material> materials;
  materials.push_back(material_from_json(top.section("material")));
  const NumericsConfig numerics = numerics_from_json(top.section("numerics"));
  top.finish();
  if (!materials[0].strength) throw ConfigError(file + ": /material/strength: expected a strength model");

  const Material& material = materials[0];
  const double rho0 = material.eos->reference_density();
  const double K = material.eos->bulk_modulus(rho0, 0.0);
  const double G = material.strength->intact_shear_modulus();
  // Yield at zero pressure of the intact matrix (the expected plateau).
  double Y = 0.0;
  {
    const double zero = 0.0, one = 1.0;
    const std::uint32_t index = 0;
    material.strength->yield_stress({&zero, &zero, &one}, &Y, std::span<const std::uint32_t>(&index, 1));
  }
  const double c_l = std::sqrt((K + 4.0 * G / 3.0) / rho0);
  const double t_end = 0.8 * (0.5 - probe) * side / c_l;  // before the release waves reach the probe
  const double t_yield = t_end / yield_times;
  const double rate = Y / (2.0 * std::sqrt(3.0) * G * t_yield);  // [1/s]
  const double dx = side / static_cast<double>(n);
  const Vec3 centre = Vec3::Constant(0.5 * side);

  ParticleStore store;
  std::int64_t id = 0;
  add_lattice(store, id, context, Vec3::Zero(), n, n, n, dx, rho0, numerics.nodes_per_h, 0, [&](const Vec3& x) {
    return Vec3(rate * (x[0] - centre[0]), -rate * (x[1] - centre[1]), 0.0);
  });
  Simulation simulation(context.comm, BoundaryBox{}, numerics, std::move(materials), std::move(store));

  // Mean and extremes of sqrt(3 J2) over the probe region.
  auto probe_stats = [&](const Simulation& s, double& mean, double& lowest, double& highest) {
    const auto& p = s.particles();
    const auto& x = p.get<field::Position>();
    const auto& S = p.get<field::DeviatoricStress>();
    const auto& local_yield = p.get<field::YieldStress>();  // Y at each particle's own P, D, alpha
    double sum = 0, count = 0, lo = 1e300, hi = -1e300;
    for (std::size_t i = 0; i < p.n_owned(); ++i) {
      if ((x[i] - centre).cwiseAbs().maxCoeff() > probe * side) continue;
      const double vm = solid::von_mises(S[i]);
      sum += vm;
      count += 1;
      lo = std::min(lo, vm / local_yield[i]);
      hi = std::max(hi, vm / local_yield[i]);
    }
    mean = s.domain().sum(sum) / s.domain().sum(count);
    lowest = s.domain().min(lo);
    highest = s.domain().max(hi);
  };
  double elastic_time = -1.0, elastic_measured = 0.0;
  nlohmann::json metrics;
  run_and_measure(simulation, t_end, context, metrics, [&](const Simulation& s) {
    if (elastic_time < 0.0 && s.time() >= t_yield / 2.0) {
      double lo, hi;
      probe_stats(s, elastic_measured, lo, hi);
      elastic_time = s.time();
    }
  });
  double mean, lowest, highest;
  probe_stats(simulation, mean, lowest, highest);
  const double elastic_expected = 2.0 * std::sqrt(3.0) * G * rate * elastic_time;
  metrics["problem"] = "plastic_yield";
  metrics["resolution"] = n;
  metrics["yield_stress_Pa"] = Y;
  metrics["strain_rate_per_s"] = rate;
  metrics["elastic_time_s"] = elastic_time;
  metrics["elastic_von_mises_expected_Pa"] = elastic_expected;
  metrics["elastic_von_mises_measured_Pa"] = elastic_measured;
  metrics["elastic_slope_rel_error"] = (elastic_measured - elastic_expected) / elastic_expected;
  metrics["final_von_mises_mean_Pa"] = mean;
  // Against each particle's own yield stress (pressure-dependent models differ from Y(P = 0)).
  metrics["final_von_mises_over_yield_min"] = lowest;
  metrics["final_von_mises_over_yield_max"] = highest;
  metrics["final_von_mises_rel_error"] = (mean - Y) / Y;
  return metrics;
}

}  // namespace deflect::solver::verify
