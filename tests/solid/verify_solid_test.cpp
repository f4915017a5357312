// The solid rungs of the verification ladder (PHYSICS.md §7), each error printed and bounded.
#include "deflect/solver/verify.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

using namespace deflect::solver;

namespace {
nlohmann::json run(const std::string& problem, int n, const nlohmann::json& overrides = nlohmann::json::object()) {
  VerifyOptions options;
  options.resolution = n;
  std::string path;
  if (!overrides.empty()) {
    path = "verify_solid_" + problem + "_" + std::to_string(n) + ".json";
    std::ofstream(path) << overrides.dump();
    options.config_path = path;
  }
  auto metrics = run_verification(problem, options, MPI_COMM_WORLD);
  if (!path.empty()) std::remove(path.c_str());
  metrics.erase("config");
  std::cout << problem << " n=" << n << ": " << metrics.dump() << "\n";
  return metrics;
}
}  // namespace

TEST_CASE("elastic wave: longitudinal speed against sqrt((K + 4G/3)/rho)", "[verify][elastic_wave]") {
  const auto m = run("elastic_wave", 32);
  const double error = m["wave_speed_rel_error"];
  std::cout << "elastic wave: c_l expected " << m["wave_speed_expected_m_s"] << " m/s, measured "
            << m["wave_speed_measured_m_s"] << " m/s, relative error " << error << "\n";
  CHECK(std::abs(error) < 0.01);
  CHECK(std::abs(m["energy_rel_drift"].get<double>()) < 1e-3);
  CHECK(m["momentum_rel_drift"].get<double>() < 1e-10);
}

TEST_CASE("elastic wave: the shear modulus is observable in the wave speed", "[verify][elastic_wave]") {
  // Without G the same box carries the bulk wave sqrt(K/rho): G enters c_l as it should.
  const auto m = run("elastic_wave", 24,
                     {{"material", {{"strength", {{"model", "von_mises"}, {"Y_Pa", 1e12}, {"G_Pa", 3.0e10}}}}}});
  const auto soft = run("elastic_wave", 24,
                        {{"material", {{"strength", {{"model", "von_mises"}, {"Y_Pa", 1e12}, {"G_Pa", 0.5e10}}}}}});
  std::cout << "elastic wave, n=24: error at G = 30 GPa " << m["wave_speed_rel_error"] << ", at G = 5 GPa "
            << soft["wave_speed_rel_error"] << "\n";
  CHECK(std::abs(m["wave_speed_rel_error"].get<double>()) < 0.02);
  CHECK(std::abs(soft["wave_speed_rel_error"].get<double>()) < 0.02);
  CHECK(m["wave_speed_measured_m_s"].get<double>() > 1.1 * soft["wave_speed_measured_m_s"].get<double>());
}

TEST_CASE("plastic yield: sqrt(3 J2) grows at 2 sqrt(3) G e t, then saturates at Y", "[verify][plastic_yield]") {
  const auto m = run("plastic_yield", 16);
  std::cout << "plastic yield: elastic slope error " << m["elastic_slope_rel_error"] << ", final sqrt(3J2)/Y in ["
            << m["final_von_mises_over_yield_min"] << ", " << m["final_von_mises_over_yield_max"] << "]\n";
  CHECK(std::abs(m["elastic_slope_rel_error"].get<double>()) < 1e-3);
  CHECK(m["final_von_mises_over_yield_max"].get<double>() < 1.0 + 1e-12);
  CHECK(m["final_von_mises_over_yield_min"].get<double>() > 0.999);
  CHECK(std::abs(m["energy_rel_drift"].get<double>()) < 1e-3);
}

TEST_CASE("plastic yield: the Collins yield strength Y_s0 sets the plateau", "[verify][plastic_yield]") {
  // At zero pressure and no damage the Collins yield is Y_s0: the plateau must follow it.
  const auto m = run("plastic_yield", 12,
                     {{"material",
                       {{"strength",
                         {{"model", "collins"}, {"Y_s0_Pa", 5e7}, {"Y_d0_Pa", 1e6}, {"G_s0_Pa", 1.5e10},
                          {"G_d0_Pa", 1e9}, {"Y_Pa", nullptr}, {"G_Pa", nullptr}}}}}});  // null removes a default key
  std::cout << "plastic yield (collins, Y_s0 = 50 MPa): plateau " << m["final_von_mises_mean_Pa"] << " Pa\n";
  CHECK(m["yield_stress_Pa"].get<double>() == 5e7);
  CHECK(m["final_von_mises_over_yield_max"].get<double>() < 1.0 + 1e-12);
  CHECK(m["final_von_mises_over_yield_min"].get<double>() > 0.999);
  // The slight compression of the sheared cube (P ~ 40 kPa) raises the Collins yield by mu_i P.
  CHECK(std::abs(m["final_von_mises_rel_error"].get<double>()) < 1e-2);
}

TEST_CASE("compaction: distension follows the analytic strain-alpha curve", "[verify][compaction]") {
  const auto m = run("compaction", 60);
  std::cout << "compaction: max |alpha - alpha(eps)| = " << m["alpha_max_abs_error"] << " down to eps = "
            << m["final_strain_measured"] << " (eps_x = " << m["eps_x"] << ", eps_c = " << m["eps_c"] << ")\n";
  CHECK(m["alpha_max_abs_error"].get<double>() < 2e-3);
  // The run must pass through the exponential into the power-law regime.
  CHECK(m["final_strain_measured"].get<double>() < m["eps_x"].get<double>());
  CHECK(std::abs(m["final_alpha_mean"].get<double>() - m["final_alpha_expected"].get<double>()) < 1e-3);
}

TEST_CASE("spall: damage grows in tension only, centred, and only behind the wave front", "[verify][spall]") {
  const auto tension = run("spall", 48);
  const auto compression = run("spall", 48, {{"mode", "compression"}});
  std::cout << "spall: tension max D " << tension["max_damage"] << ", damaged mass fraction "
            << tension["damaged_mass_fraction"] << ", mean |x - centre| of damage "
            << tension["damage_mean_distance_from_centre_m"] << " m; compression max D " << compression["max_damage"]
            << "\n";
  CHECK(tension["max_damage"].get<double>() > 0.5);
  CHECK(tension["max_damage_beyond_wave_front"].get<double>() == 0.0);
  // Damage sits at the middle plane where the tension starts (within 5% of the rod length).
  CHECK(tension["damage_mean_distance_from_centre_m"].get<double>() < 0.05);
  CHECK(compression["max_damage"].get<double>() == 0.0);
  CHECK(std::abs(tension["energy_rel_drift"].get<double>()) < 1e-3);
}
