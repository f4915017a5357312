// The contract every equation of state must meet, run over every EOS and every named parameter
// set: thermodynamic consistency (analytic derivatives and c^2 against finite differences),
// c^2 > 0 and finite P everywhere on a (rho, u) grid, and P (and c^2 where the model promises it)
// continuous across every regime boundary. Each error is printed and bounded.
#include "deflect/solver/eos.hpp"
#include "deflect/solver/materials/linear_eos.hpp"
#include "deflect/solver/materials/material_table.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

using namespace deflect::solver;

namespace {

/// A regime boundary: at rho = at * rho0 (crossing density) or at u = at (crossing energy), over
/// a range of the other variable.
struct Boundary {
  std::string label;
  bool crosses_density;  // false: crosses energy
  double at;             // rho/rho0 [1] or u [J/kg]
  double other_lo, other_hi;  // u [J/kg] or rho/rho0 [1]
  bool c2_continuous;    // c^2 also continuous (no kink of P in the crossing direction)
};

struct EosCase {
  std::string label;
  std::unique_ptr<EquationOfState> eos;
  double pressure_scale;  // [Pa] A for Tillotson, rho0 C0^2 for Mie-Grueneisen
  double u_max;           // [J/kg] top of the grid
  std::vector<Boundary> boundaries;
  double c_min;           // [m/s] the floor evaluate() applies
};

/// A Tillotson case with the boundaries every set has (mu = 0, u = E_iv, u = E_cv) and density
/// crossings (label, rho/rho0) where P is continuous and c^2 has a kink, over the whole energy range.
EosCase tillotson_case(const TillotsonParameters& p, std::unique_ptr<TillotsonEos> eos, const std::string& variant,
                       const std::vector<std::pair<std::string, double>>& density_kinks = {}) {
  const double c_min = eos->min_sound_speed();
  const double u_hi = 20.0 * p.E_cv_J_kg;
  std::vector<Boundary> b = {
      {"mu = 0", true, 1.0, 1e3, u_hi, true},
      {"u = E_iv (mu < 0)", false, p.E_iv_J_kg, 0.05, 0.999, false},
      {"u = E_cv (mu < 0)", false, p.E_cv_J_kg, 0.05, 0.999, false},
  };
  for (const auto& [label, eta] : density_kinks) b.push_back({label, true, eta, 1e3, u_hi, false});
  return {"tillotson " + p.name + " (" + variant + ")", std::move(eos), p.A_Pa, u_hi, b, c_min};
}

std::vector<EosCase> all_cases() {
  std::vector<EosCase> cases;
  for (const auto& p : tillotson_materials()) {
    for (const auto option : {ExpandedColdB::classic, ExpandedColdB::drop}) {
      cases.push_back(tillotson_case(p, std::make_unique<TillotsonEos>(p, option),
                                     option == ExpandedColdB::drop ? "drop B" : "classic B"));
    }
  }
  // The cold cut (Melosh's 0.8 rho0, ramped to 0 at 0.7 rho0) on the impactor's and the asteroid's
  // sets: P continuous across both ends of the ramp, c^2 with a kink there.
  for (const char* name : {"aluminium", "sio2"}) {
    const TillotsonParameters& p = *find_tillotson_material(name);
    auto eos = std::make_unique<TillotsonEos>(p, ExpandedColdB::classic, 0.01, ColdExpansionCut{0.8, 0.7});
    cases.push_back(tillotson_case(p, std::move(eos), "cold cut 0.8/0.7",
                                   {{"eta = eta_min", 0.8}, {"eta = eta_zero", 0.7}}));
  }
  for (const auto& p : mie_gruneisen_materials()) {
    auto eos = std::make_unique<MieGruneisenEos>(p);
    const double c_min = eos->min_sound_speed();
    const double cap = 1.0 + eos->compression_cap();
    cases.push_back({"mie_gruneisen " + p.name, std::move(eos), p.rho0_kg_m3 * p.C0_m_s * p.C0_m_s, 1e8,
                     {{"mu = 0", true, 1.0, 0.0, 1e8, true}, {"mu = mu_cap", true, cap, 0.0, 1e8, true}}, c_min});
  }
  // Linear EOS with LAMMPS impact3d's aluminium plate (K = 70 GPa / (3 (1 - 2*0.3)), rho0 2700 kg/m^3):
  // no regime boundaries, c = c0 everywhere.
  const double K_al_Pa = 7e10 / (3.0 * (1.0 - 2.0 * 0.3));
  auto linear = std::make_unique<LinearEos>(2700.0, std::sqrt(K_al_Pa / 2700.0));
  const double c0 = linear->reference_sound_speed();
  cases.push_back({"linear (Al plate)", std::move(linear), K_al_Pa, 1e8, {}, c0});
  return cases;
}

std::vector<double> linspace(double lo, double hi, int n) {
  std::vector<double> out;
  for (int k = 0; k < n; ++k) out.push_back(lo + (hi - lo) * k / (n - 1));
  return out;
}

bool near_boundary(const EosCase& c, double rho_rel, double u) {
  for (const auto& b : c.boundaries) {
    if (b.crosses_density ? std::abs(rho_rel - b.at) < 1e-4 * b.at : std::abs(u - b.at) < 1e-4 * b.at) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("EOS contract: analytic derivatives and c^2 match finite differences", "[eos][contract]") {
  for (const auto& c : all_cases()) {
    const double rho0 = c.eos->reference_density();
    double worst_drho = 0, worst_du = 0, worst_c2 = 0;
    int compared = 0;
    // Grid points chosen off the regime boundaries; u > 0 (Tillotson evaluates u < 0 as 0).
    for (const double rho_rel : linspace(0.0713, 3.4313, 41)) {
      for (const double u : linspace(0.0137 * c.u_max, c.u_max, 41)) {
        if (near_boundary(c, rho_rel, u)) continue;
        const double rho = rho_rel * rho0;
        const double h_rho = 1e-6 * rho, h_u = 1e-6 * u;  // central-difference steps
        const ThermoPoint t = c.eos->thermo(rho, u);
        const double fd_drho = (c.eos->thermo(rho + h_rho, u).pressure - c.eos->thermo(rho - h_rho, u).pressure) / (2 * h_rho);
        const double fd_du = (c.eos->thermo(rho, u + h_u).pressure - c.eos->thermo(rho, u - h_u).pressure) / (2 * h_u);
        // Scales keep the relative error meaningful where a derivative passes through zero.
        const double scale_drho = std::abs(t.dP_drho) + c.pressure_scale / rho0;  // [m^2/s^2]
        const double scale_du = std::abs(t.dP_du) + rho0;                        // [kg/m^3]
        worst_drho = std::max(worst_drho, std::abs(fd_drho - t.dP_drho) / scale_drho);
        worst_du = std::max(worst_du, std::abs(fd_du - t.dP_du) / scale_du);
        // The c evaluate() returns against c^2 built from the finite differences (unfloored points).
        double P = 0, sound = 0;
        c.eos->evaluate_one(rho, u, P, sound);
        const double fd_c2 = fd_drho + P / (rho * rho) * fd_du;
        if (fd_c2 > 1.01 * c.c_min * c.c_min) {
          worst_c2 = std::max(worst_c2, std::abs(sound * sound - fd_c2) / (std::abs(fd_c2) + c.pressure_scale / rho0));
        }
        ++compared;
      }
    }
    INFO(c.label);
    std::cout << c.label << ": " << compared << " states, max rel. error dP/drho " << worst_drho << ", dP/du "
              << worst_du << ", c^2 " << worst_c2 << "\n";
    CHECK(compared > 1000);
    CHECK(worst_drho < 1e-6);
    CHECK(worst_du < 1e-6);
    CHECK(worst_c2 < 1e-6);
  }
}

TEST_CASE("EOS contract: c^2 > 0 and P finite on a (rho, u) grid", "[eos][contract]") {
  for (const auto& c : all_cases()) {
    const double rho0 = c.eos->reference_density();
    int states = 0, floored = 0, bad = 0;
    double min_c = 1e300, min_c2_compressed = 1e300;
    std::vector<double> energies = linspace(0.0, c.u_max, 61);
    energies.push_back(-1e3);  // a small negative energy, as integration error can produce
    for (const double rho_rel : linspace(0.02, 4.0, 81)) {
      for (const double u : energies) {
        const double rho = rho_rel * rho0;
        double P = 0, sound = 0;
        c.eos->evaluate_one(rho, u, P, sound);
        const ThermoPoint t = c.eos->thermo(rho, u);
        ++states;
        if (!std::isfinite(P) || !std::isfinite(sound) || !(sound > 0.0)) ++bad;
        if (t.sound_speed_squared() < c.c_min * c.c_min) ++floored;
        // The floor must be exactly max(c^2, c_min^2), never a different value.
        CHECK(sound == Approx(std::sqrt(std::max(t.sound_speed_squared(), c.c_min * c.c_min))).epsilon(1e-12));
        min_c = std::min(min_c, sound);
        if (rho_rel >= 1.0 && u >= 0.0) min_c2_compressed = std::min(min_c2_compressed, t.sound_speed_squared());
      }
    }
    INFO(c.label);
    const double c0 = c.eos->reference_sound_speed();
    std::cout << c.label << ": " << states << " states, " << bad << " with non-finite P or c <= 0, " << floored
              << " on the c floor (" << c.c_min << " m/s), min c " << min_c << " m/s, min c^2 in compression / c0^2 "
              << min_c2_compressed / (c0 * c0) << "\n";
    CHECK(bad == 0);
    CHECK(min_c >= c.c_min * (1.0 - 1e-12));
    // Under compression the analytic c^2 needs no floor: every term of dP/drho and of
    // (P/rho^2) dP/du is >= 0 there, so c^2 >= c0^2 (A/rho0 for Tillotson, C0^2 for
    // Mie-Grueneisen; the (1 - Gamma0/2) factor of copper's Gamma0 = 2.02 costs < 1%).
    CHECK(min_c2_compressed > 0.99 * c0 * c0);
    CHECK(floored < states / 2);  // the floor is a guard for stretched cold states, not the rule
  }
}

TEST_CASE("EOS contract: P continuous across every regime boundary (and c^2 where smooth)", "[eos][contract]") {
  for (const auto& c : all_cases()) {
    const double rho0 = c.eos->reference_density();
    for (const auto& b : c.boundaries) {
      double worst_p = 0, worst_c2 = 0;
      const double eps = 1e-10;  // relative half-width of the crossing
      for (const double other : linspace(b.other_lo, b.other_hi, 200)) {
        double rho_lo, rho_hi, u_lo, u_hi;
        if (b.crosses_density) {
          rho_lo = b.at * (1 - eps) * rho0, rho_hi = b.at * (1 + eps) * rho0, u_lo = u_hi = other;
        } else {
          rho_lo = rho_hi = other * rho0, u_lo = b.at * (1 - eps), u_hi = b.at * (1 + eps);
        }
        const ThermoPoint lo = c.eos->thermo(rho_lo, u_lo), hi = c.eos->thermo(rho_hi, u_hi);
        // Jumps relative to the local magnitude of P (resp. c^2) and of its change per unit
        // relative step, so a steep but smooth branch (the Hugoniot near its cap) is not a "jump".
        const double p_local = c.pressure_scale + std::abs(lo.pressure) + std::abs(rho_lo * lo.dP_drho) +
                               std::abs(u_lo * lo.dP_du);
        worst_p = std::max(worst_p, std::abs(hi.pressure - lo.pressure) / p_local);
        const double c2_local = c.pressure_scale / rho0 + std::abs(lo.sound_speed_squared());
        worst_c2 = std::max(worst_c2, std::abs(hi.sound_speed_squared() - lo.sound_speed_squared()) / c2_local);
      }
      INFO(c.label << ", " << b.label);
      std::cout << c.label << ", " << b.label << ": max rel. jump of P " << worst_p << ", of c^2 "
                << worst_c2 << (b.c2_continuous ? "" : " (c^2 has a kink here by construction)") << "\n";
      // A smooth function changes by O(eps * slope) across 2 eps; a true jump would be O(1).
      CHECK(worst_p < 1e-7);
      if (b.c2_continuous) CHECK(worst_c2 < 1e-6);
    }
  }
}

TEST_CASE("EOS contract: bulk modulus, reference sound speed and Grueneisen parameter", "[eos][contract]") {
  for (const auto& c : all_cases()) {
    const double rho0 = c.eos->reference_density();
    double P = 0, sound = 0;
    c.eos->evaluate_one(rho0, 0.0, P, sound);
    INFO(c.label);
    // At the reference state P = 0 (both models), so c^2 = dP/drho = A/rho0 or C0^2 exactly.
    CHECK(std::abs(P) <= 1e-9 * c.pressure_scale);
    CHECK(c.eos->reference_sound_speed() == Approx(sound).epsilon(1e-12));
    CHECK(c.eos->bulk_modulus(rho0, 0.0) == Approx(c.pressure_scale).epsilon(1e-12));
    const double u = 0.3 * c.u_max, rho = 1.2 * rho0;
    const ThermoPoint t = c.eos->thermo(rho, u);
    CHECK(c.eos->gruneisen(rho, u) == Approx(t.dP_du / rho).epsilon(1e-12));
  }
}
