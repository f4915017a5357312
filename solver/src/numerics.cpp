#include "deflect/solver/numerics.hpp"

namespace deflect::solver {

NumericsConfig numerics_from_json(ConfigSection s) {
  NumericsConfig n;
  n.kernel = kernel_type_from_name(
      s.choice("kernel", kernel_name(n.kernel), {"cubic_spline", "quintic_spline", "wendland_c4"}));
  n.nodes_per_h = s.number("nodes_per_h", n.nodes_per_h, 0.8, 3.0);
  n.density = s.choice("density", "continuity", {"continuity", "summation"}) == "summation" ? DensityMode::summation
                                                                                            : DensityMode::continuity;
  n.cfl = s.number("cfl", n.cfl, 0.0, 1.0, false);
  n.max_dt_growth = s.number("max_dt_growth", n.max_dt_growth, 1.0, 10.0);
  n.max_energy_growth = s.number("max_energy_growth", n.max_energy_growth, 1.0, 1e12, false);
  n.max_h_ratio = s.number("max_h_ratio", n.max_h_ratio, 1.0, 10.0, false);
  n.h_min = s.number("h_min_m", n.h_min, 0.0, 1e300);
  n.h_max = s.number("h_max_m", n.h_max, 0.0, 1e300, false);
  n.rebalance_interval = static_cast<int>(s.integer("rebalance_interval", n.rebalance_interval, 1, 1000000));
  n.neighbour_skin = s.number("neighbour_skin", n.neighbour_skin, 0.0, 1.0);
  n.newton_across_ranks = s.boolean("newton_across_ranks", n.newton_across_ranks);
  auto stress = s.section("artificial_stress");
  n.artificial_stress.epsilon = stress.number("epsilon", n.artificial_stress.epsilon, 0.0, 1.0);
  n.artificial_stress.exponent = stress.number("exponent", n.artificial_stress.exponent, 1.0, 10.0);
  stress.finish();
  n.stress_rotation =
      s.choice("stress_rotation", "jaumann", {"jaumann", "none"}) == "none" ? StressRotation::none : StressRotation::jaumann;
  n.correct_velocity_gradient = s.boolean("correct_velocity_gradient", n.correct_velocity_gradient);
  n.min_density_fraction = s.number("min_density_fraction", n.min_density_fraction, 0.0, 1.0);
  auto visc = s.section("viscosity");
  n.viscosity.linear = visc.number("linear", n.viscosity.linear, 0.0, 10.0);
  n.viscosity.quadratic = visc.number("quadratic", n.viscosity.quadratic, 0.0, 20.0);
  n.viscosity.epsilon = visc.number("epsilon", n.viscosity.epsilon, 0.0, 1.0, false);
  n.viscosity.reconstruction = visc.boolean("reconstruction", n.viscosity.reconstruction);
  visc.finish();
  auto conduct = s.section("conductivity");
  n.viscosity.conductivity.alpha = conduct.number("alpha_u", n.viscosity.conductivity.alpha, 0.0, 10.0);
  n.viscosity.conductivity.signal = conduct.choice("signal", "pressure", {"pressure", "velocity"}) == "velocity"
                                        ? ConductivitySignal::velocity
                                        : ConductivitySignal::pressure;
  conduct.finish();
  auto bins = s.section("time_bins");
  n.time_bins.max_bins = static_cast<int>(bins.integer("max_bins", n.time_bins.max_bins, 0, 20));
  n.time_bins.limiter_bins = static_cast<int>(bins.integer("limiter_bins", n.time_bins.limiter_bins, 1, 20));
  bins.finish();
  s.finish();
  if (n.h_min >= n.h_max) s.fail("h_min_m", "h_min_m < h_max_m");
  return n;
}

nlohmann::json to_json(const NumericsConfig& n) {
  return {{"kernel", kernel_name(n.kernel)},
          {"nodes_per_h", n.nodes_per_h},
          {"density", n.density == DensityMode::summation ? "summation" : "continuity"},
          {"cfl", n.cfl},
          {"max_dt_growth", n.max_dt_growth},
          {"max_energy_growth", n.max_energy_growth},
          {"max_h_ratio", n.max_h_ratio},
          {"h_min_m", n.h_min},
          {"h_max_m", n.h_max},
          {"rebalance_interval", n.rebalance_interval},
          {"neighbour_skin", n.neighbour_skin},
          {"newton_across_ranks", n.newton_across_ranks},
          {"artificial_stress", {{"epsilon", n.artificial_stress.epsilon}, {"exponent", n.artificial_stress.exponent}}},
          {"stress_rotation", n.stress_rotation == StressRotation::none ? "none" : "jaumann"},
          {"correct_velocity_gradient", n.correct_velocity_gradient},
          {"min_density_fraction", n.min_density_fraction},
          {"viscosity",
           {{"linear", n.viscosity.linear}, {"quadratic", n.viscosity.quadratic}, {"epsilon", n.viscosity.epsilon},
            {"reconstruction", n.viscosity.reconstruction}}},
          {"conductivity",
           {{"alpha_u", n.viscosity.conductivity.alpha},
            {"signal", n.viscosity.conductivity.signal == ConductivitySignal::velocity ? "velocity" : "pressure"}}},
          {"time_bins", {{"max_bins", n.time_bins.max_bins}, {"limiter_bins", n.time_bins.limiter_bins}}}};
}

}  // namespace deflect::solver
