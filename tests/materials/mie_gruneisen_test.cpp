// Mie-Grueneisen EOS: hand reference points, the Rankine-Hugoniot jump conditions of its own
// U_s-u_p fit (an independent derivation of the Hugoniot), and the JSON reader's refusals.
#include "deflect/solver/eos.hpp"
#include "deflect/solver/materials/material_table.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>

using namespace deflect::solver;

namespace {
double pressure(const EquationOfState& eos, double rho, double u) {
  double p = 0, c = 0;
  eos.evaluate_one(rho, u, p, c);
  return p;
}
std::unique_ptr<EquationOfState> from_json(const std::string& text) {
  auto doc = nlohmann::json::parse(text);
  ConfigSection section(doc, "run.json", "/impactor/material/eos");
  return EosRegistry::instance().create(section);
}
}  // namespace

// Aluminium 6061 (rho0 = 2703 kg/m^3, C0 = 5240 m/s, s = 1.4, Gamma0 = 1.97), by hand:
//   rho0 C0^2 = 2703 * 5240^2 = 7.42178928e10 Pa, Gamma0 rho0 u = 1.97 * 2703 * 1e5 = 5.32491e8 Pa.
TEST_CASE("Mie-Grueneisen: hand reference points", "[eos][mie_gruneisen]") {
  const MieGruneisenEos al(*find_mie_gruneisen_material("aluminium_6061"));
  // Compression mu = 0.1 (rho = 2973.3), u = 1e5:
  //   P = 7.42178928e9 * (1 + (1 - 0.985) * 0.1) / (1 - 0.4 * 0.1)^2 + 5.32491e8
  //     = 7.42178928e9 * 1.0015 / 0.9216 + 5.32491e8 = 8.06523650e9 + 5.32491e8 = 8.59772750e9 Pa
  CHECK(pressure(al, 2973.3, 1e5) == Approx(8.59772750e9).epsilon(1e-8));
  // Tension mu = -0.1 (rho = 2432.7), u = 1e5: P = -7.42178928e9 + 5.32491e8 = -6.88929828e9 Pa
  CHECK(pressure(al, 2432.7, 1e5) == Approx(-6.88929828e9).epsilon(1e-8));
  // Reference state: P = 0, c = C0.
  double p = 1, c = 0;
  al.evaluate_one(2703.0, 0.0, p, c);
  CHECK(p == 0.0);
  CHECK(c == Approx(5240.0).epsilon(1e-14));
}

TEST_CASE("Mie-Grueneisen: states on the Hugoniot satisfy the Rankine-Hugoniot conditions", "[eos][mie_gruneisen]") {
  // Mass, momentum and energy jumps from rest: rho = rho0 U_s / (U_s - u_p), P = rho0 U_s u_p,
  // u = u_p^2 / 2. With U_s = C0 + s u_p the EOS must return exactly that P at (rho, u).
  for (const auto& p : mie_gruneisen_materials()) {
    const MieGruneisenEos eos(p);
    double worst = 0;
    for (const double up : {100.0, 500.0, 1000.0, 2000.0, 3000.0}) {  // [m/s]
      const double us = p.C0_m_s + p.s * up;
      const double rho = p.rho0_kg_m3 * us / (us - up);
      const double hugoniot = p.rho0_kg_m3 * us * up;
      worst = std::max(worst, std::abs(pressure(eos, rho, 0.5 * up * up) / hugoniot - 1.0));
    }
    std::cout << "mie_gruneisen " << p.name << ": max rel. deviation from the Hugoniot " << worst << "\n";
    INFO(p.name);
    CHECK(worst < 1e-12);
  }
}

TEST_CASE("Mie-Grueneisen: extreme compression continues along the tangent, finite", "[eos][mie_gruneisen]") {
  const MieGruneisenEos al(*find_mie_gruneisen_material("aluminium_6061"));
  // The pole of the fit sits at mu = 1/(s - 1) = 2.5; the cap at mu = 0.8/0.4 = 2.
  CHECK(al.compression_cap() == Approx(2.0));
  const double rho_cap = 3.0 * 2703.0;
  const ThermoPoint at = al.thermo(rho_cap, 0.0), beyond = al.thermo(4.0 * 2703.0, 0.0);
  // Beyond the cap: P = P(cap) + dP/drho(cap) * (rho - rho_cap), c^2 stays that of the cap.
  CHECK(beyond.pressure == Approx(at.pressure + at.dP_drho * 2703.0).epsilon(1e-12));
  CHECK(beyond.dP_drho == Approx(at.dP_drho).epsilon(1e-12));
  CHECK(std::isfinite(al.thermo(100.0 * 2703.0, 1e9).pressure));
}

TEST_CASE("Mie-Grueneisen: by name from JSON, overridable by value, bad sets refused", "[eos][mie_gruneisen][config]") {
  const auto al = from_json(R"({"type": "mie_gruneisen", "material": "aluminium_6061", "gamma0": 2.1})");
  const auto& m = dynamic_cast<const MieGruneisenEos&>(*al);
  CHECK(m.parameters().gamma0 == 2.1);
  CHECK(m.parameters().C0_m_s == 5240.0);
  CHECK(from_json(R"({"type": "mie_gruneisen", "material": "granite"})")->reference_density() == 2630.0);
  CHECK_THROWS_WITH(from_json(R"({"type": "mie_gruneisen", "material": "copper", "C0_m_s": -3})"),
                    Catch::Contains("/impactor/material/eos/C0_m_s") && Catch::Contains("(0, 20000]"));
  CHECK_THROWS_WITH(from_json(R"({"type": "mie_gruneisen", "material": "copper", "s": 7})"),
                    Catch::Contains("/s") && Catch::Contains("[0, 5]"));
  CHECK_THROWS_WITH(from_json(R"({"type": "mie_gruneisen", "rho0_kg_m3": 2000, "C0_m_s": 3000, "s": 1.5})"),
                    Catch::Contains("/gamma0: expected a number (required)"));
  MieGruneisenParameters bad = *find_mie_gruneisen_material("copper");
  bad.gamma0 = -1.0;
  CHECK_THROWS_WITH(MieGruneisenEos(bad), Catch::Contains("gamma0") && Catch::Contains("[0, 10]"));
  // Every named set has its source written down.
  for (const auto& p : mie_gruneisen_materials()) CHECK(!p.source.empty());
}
