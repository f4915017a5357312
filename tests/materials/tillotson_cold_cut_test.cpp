// Tillotson's cold cut (ColdExpansionCut): hand values in the ramp and below it, the stiffness
// it removes at the state where an aluminium impactor particle blew up, and the JSON reader.
#include "deflect/solver/eos.hpp"
#include "deflect/solver/materials/material_table.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>
#include <string>

using namespace deflect::solver;

namespace {
TillotsonEos aluminium(ColdExpansionCut cut = {}) {
  return TillotsonEos(*find_tillotson_material("aluminium"), ExpandedColdB::classic, 0.01, cut);
}
std::unique_ptr<EquationOfState> from_json(const std::string& text) {
  auto doc = nlohmann::json::parse(text);
  ConfigSection section(doc, "run.json", "/impactor/material/eos");
  return EosRegistry::instance().create(section);
}
constexpr ColdExpansionCut kMeloshCut{0.8, 0.7};
}  // namespace

// Aluminium: rho0 = 2700 kg/m^3, a = 0.5, b = 1.63, A = 7.52e10 Pa, B = 6.5e10 Pa, alpha = beta = 5,
// E0 = 5e6, E_iv = 3e6, E_cv = 1.39e7 J/kg.
TEST_CASE("Tillotson cold cut: the cold pressure ramps to zero between eta_min and eta_zero", "[eos][tillotson]") {
  const auto classic = aluminium();
  const auto cut = aluminium(kMeloshCut);
  // Cold expanded, eta = 0.75 (rho = 2025), u = 1e5 < E_iv:
  //   omega = 1 + 1e5 / (5e6 * 0.5625) = 1.03555556
  //   P_c = (0.5 + 1.63 / 1.03555556) * 2025 * 1e5 + 7.52e10 * (-0.25) + 6.5e10 * 0.0625 = -1.43175080e10 Pa
  //   f = (0.75 - 0.7) / (0.8 - 0.7) = 0.5, so P = -7.15875402e9 Pa.
  CHECK(classic.thermo(2025.0, 1e5).pressure == Approx(-1.43175080e10).epsilon(1e-8));
  CHECK(cut.thermo(2025.0, 1e5).pressure == Approx(-7.15875402e9).epsilon(1e-8));
  // Above eta_min and in compression nothing changes, bit for bit.
  for (const double rho : {2200.0, 2600.0, 2700.0, 3100.0}) {
    for (const double u : {0.0, 1e6, 5e6, 2e7}) {
      INFO("rho " << rho << " u " << u);
      CHECK(cut.thermo(rho, u).pressure == classic.thermo(rho, u).pressure);
      CHECK(cut.thermo(rho, u).dP_drho == classic.thermo(rho, u).dP_drho);
    }
  }
  // Below eta_zero a cold state carries no pressure, and the blend keeps only its vapour end.
  CHECK(cut.thermo(1000.0, 1e5).pressure == 0.0);
  // P is continuous at both ends of the ramp (the derivative has kinks there).
  for (const double eta : {0.8, 0.7}) {
    const double rho = eta * 2700.0, step = 1e-9 * rho;
    const double below = cut.thermo(rho - step, 1e5).pressure, above = cut.thermo(rho + step, 1e5).pressure;
    std::cout << "cold cut: P jump across eta = " << eta << ": " << std::abs(above - below) << " Pa\n";
    CHECK(std::abs(above - below) < 1e-6 * 7.52e10);
  }
}

TEST_CASE("Tillotson cold cut: removes the blend's stiffness in hot, strongly expanded states", "[eos][tillotson]") {
  // The state at which an impactor particle of the 0.5 m ladder rung (granite target) blew up:
  // rho = 2.7 kg/m^3 (eta = 0.001, the density floor), u = 1.388e7 J/kg, just below E_cv.
  //   chi = 999, so P_e = a rho u = 0.5 * 2.7 * 1.388e7 = 1.87380e7 Pa (the exponentials vanish);
  //   P_c = A mu + B mu^2 + ~a rho u = -1.02360e10 Pa; w_hot = (1.388e7 - 3e6) / 1.09e7 = 0.99816514.
  //   Classic: P = w_hot P_e + (1 - w_hot) P_c = -7.80e4 Pa, with dP/du ~ (P_e - P_c) / 1.09e7, a
  //   Grueneisen parameter (1/rho) dP/du ~ 348: a change of u by 1e-7 of itself moves P by ~5 kPa,
  //   and the explicit energy update oscillated with growing amplitude at the finest time bin.
  //   Cut: P = w_hot P_e = 1.87036e7 Pa and (1/rho) dP/du = (P_e / 1.09e7 + w_hot a rho) / rho = 1.136.
  const double rho = 2.7, u = 1.388e7;
  const ThermoPoint classic = aluminium().thermo(rho, u);
  const ThermoPoint cut = aluminium(kMeloshCut).thermo(rho, u);
  const double gruneisen_classic = classic.dP_du / rho, gruneisen_cut = cut.dP_du / rho;
  std::cout << "aluminium at rho 2.7 kg/m^3, u 1.388e7 J/kg: P classic " << classic.pressure << " Pa, cut "
            << cut.pressure << " Pa; (1/rho) dP/du classic " << gruneisen_classic << ", cut " << gruneisen_cut << "\n";
  CHECK(classic.pressure == Approx(-7.8027e4).epsilon(1e-3));
  CHECK(gruneisen_classic > 300.0);
  CHECK(cut.pressure == Approx(1.87036183e7).epsilon(1e-8));
  CHECK(gruneisen_cut == Approx(1.1357798).epsilon(1e-6));
}

TEST_CASE("Tillotson cold cut: read from JSON, bad cuts refused", "[eos][tillotson][config]") {
  const auto eos = from_json(
      R"({"type": "tillotson", "material": "aluminium", "cold_cut_eta_min": 0.8, "cold_cut_eta_zero": 0.7})");
  const auto& t = dynamic_cast<const TillotsonEos&>(*eos);
  CHECK(t.cold_cut().eta_min == 0.8);
  CHECK(t.cold_cut().eta_zero == 0.7);
  CHECK_FALSE(dynamic_cast<const TillotsonEos&>(*from_json(R"({"type": "tillotson", "material": "sio2"})")).cold_cut().on());
  CHECK_THROWS_WITH(from_json(R"({"type": "tillotson", "material": "aluminium", "cold_cut_eta_min": 0.7, "cold_cut_eta_zero": 0.8})"),
                    Catch::Contains("/impactor/material/eos/cold_cut_eta_zero") && Catch::Contains("[0, cold_cut_eta_min = 0.7)"));
  CHECK_THROWS_WITH(from_json(R"({"type": "tillotson", "material": "aluminium", "cold_cut_eta_min": 1.2})"),
                    Catch::Contains("/impactor/material/eos/cold_cut_eta_min") && Catch::Contains("[0, 1]"));
  CHECK_THROWS_WITH(from_json(R"({"type": "tillotson", "material": "aluminium", "cold_cut_eta_zero": 0.5})"),
                    Catch::Contains("/impactor/material/eos/cold_cut_eta_min"));
  CHECK_THROWS_WITH(aluminium({0.5, 0.6}), Catch::Contains("cold_cut_eta_zero < cold_cut_eta_min"));
}
