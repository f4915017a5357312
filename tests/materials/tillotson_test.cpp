// Tillotson EOS: hand-computed reference points in each regime, the compiled table against
// configs/materials/tillotson.csv, the SiO2 set, and the JSON reader's refusals.
#include "deflect/solver/eos.hpp"
#include "deflect/solver/materials/material_table.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

using namespace deflect::solver;

namespace {
TillotsonEos granite(ExpandedColdB option = ExpandedColdB::classic) {
  return TillotsonEos(*find_tillotson_material("granite"), option);
}
double pressure(const EquationOfState& eos, double rho, double u) {
  double p = 0, c = 0;
  eos.evaluate_one(rho, u, p, c);
  return p;
}
std::unique_ptr<EquationOfState> from_json(const std::string& text) {
  auto doc = nlohmann::json::parse(text);
  ConfigSection section(doc, "run.json", "/target/material/eos");
  return EosRegistry::instance().create(section);
}
}  // namespace

// Granite (rho0 = 2680 kg/m^3, a = 0.5, b = 1.3, A = B = 1.8e10 Pa, alpha = beta = 5,
// E0 = 1.6e7, E_iv = 3.5e6, E_cv = 1.8e7 J/kg), evaluated by hand:
TEST_CASE("Tillotson: hand reference points in all four regimes", "[eos][tillotson]") {
  const auto eos = granite();
  // Compressed: rho = 2948 (eta = 1.1, mu = 0.1), u = 1e6.
  //   omega = 1 + 1e6 / (1.6e7 * 1.21) = 1.05165289
  //   P = (0.5 + 1.3/1.05165289) * 2948 * 1e6 + 1.8e10 * 0.1 + 1.8e10 * 0.01
  //     = 1.73614931 * 2.948e9 + 1.8e9 + 1.8e8 = 5.11816817e9 + 1.98e9 = 7.09816817e9 Pa
  CHECK(pressure(eos, 2948.0, 1e6) == Approx(7.09816817e9).epsilon(1e-8));
  // Cold expanded: rho = 2412 (eta = 0.9, mu = -0.1), u = 1e6 < E_iv.
  //   omega = 1 + 1e6 / (1.6e7 * 0.81) = 1.07716049
  //   P = (0.5 + 1.3/1.07716049) * 2412 * 1e6 - 1.8e9 + 1.8e8
  //     = 1.70687679 * 2.412e9 - 1.62e9 = 4.11698682e9 - 1.62e9 = 2.49698682e9 Pa
  //   and without B mu^2 ("drop"): 2.49698682e9 - 1.8e8 = 2.31698682e9 Pa
  CHECK(pressure(eos, 2412.0, 1e6) == Approx(2.49698682e9).epsilon(1e-8));
  CHECK(pressure(granite(ExpandedColdB::drop), 2412.0, 1e6) == Approx(2.31698682e9).epsilon(1e-8));
  // Hot expanded: rho = 2412, u = 3e7 > E_cv. chi = 1/0.9 - 1 = 0.111111,
  //   omega = 1 + 3e7 / (1.6e7 * 0.81) = 3.31481481
  //   P = 0.5 * 2412 * 3e7 + [1.3 * 2412 * 3e7 / 3.31481481 + 1.8e10 * (-0.1) e^{-0.555556}] e^{-0.0617284}
  //     = 3.618e10 + [2.83781e10 - 1.03276e9] * 0.940138 = 3.618e10 + 2.57084e10 = 6.18884e10 Pa
  CHECK(pressure(eos, 2412.0, 3e7) == Approx(6.18883608e10).epsilon(1e-8));
  // Blend: rho = 2412, u = 1e7 (E_iv < u < E_cv). P_e(2412, 1e7) = 2.77287657e10 and
  //   P_c(2412, 1e7) = 2.81392056e10 by the two formulas above, so
  //   P = [(1e7 - 3.5e6) * 2.77287657e10 + (1.8e7 - 1e7) * 2.81392056e10] / 1.45e7 = 2.79552153e10 Pa
  CHECK(pressure(eos, 2412.0, 1e7) == Approx(2.79552153e10).epsilon(1e-8));
  // Reference state: P = 0 and c = c0 = sqrt(1.8e10 / 2680) = 2591.6053 m/s.
  double p = 1, c = 0;
  eos.evaluate_one(2680.0, 0.0, p, c);
  CHECK(p == 0.0);
  CHECK(c == Approx(2591.6053).epsilon(1e-7));
}

TEST_CASE("Tillotson: the compiled table equals configs/materials/tillotson.csv", "[eos][tillotson][table]") {
  std::ifstream csv(std::string(DEFLECT_SOURCE_DIR) + "/configs/materials/tillotson.csv");
  REQUIRE(csv);
  std::string line;
  int rows = 0;
  bool header_seen = false;
  while (std::getline(csv, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (!header_seen) {  // column order as the code reads it
      CHECK(line == "material,rho0,a,b,A,B,alpha,beta,E0,E_iv,E_cv");
      header_seen = true;
      continue;
    }
    std::stringstream fields(line);
    std::string name, cell;
    std::getline(fields, name, ',');
    std::vector<double> values;
    while (std::getline(fields, cell, ',')) values.push_back(std::stod(cell));
    REQUIRE(values.size() == 10);
    const TillotsonParameters* p = find_tillotson_material(name);
    INFO(name);
    REQUIRE(p != nullptr);
    const double compiled[10] = {p->rho0_kg_m3, p->a,    p->b,       p->A_Pa,      p->B_Pa,
                                 p->alpha,      p->beta, p->E0_J_kg, p->E_iv_J_kg, p->E_cv_J_kg};
    for (int k = 0; k < 10; ++k) CHECK(compiled[k] == values[k]);
    ++rows;
  }
  CHECK(rows == 4);
  CHECK(tillotson_materials().size() == 5);  // the CSV's rows and sio2
}

TEST_CASE("Tillotson: the SiO2 set is granite moved to rho0 = 2650 at the same wave speed", "[eos][tillotson]") {
  const auto& g = *find_tillotson_material("granite");
  const auto& q = *find_tillotson_material("sio2");
  CHECK(q.rho0_kg_m3 == 2650.0);
  const TillotsonEos sio2(q), gran(g);
  std::cout << "sio2: c0 = " << sio2.reference_sound_speed() << " m/s, granite c0 = " << gran.reference_sound_speed()
            << " m/s, A = " << q.A_Pa << " Pa\n";
  CHECK(sio2.reference_sound_speed() == Approx(gran.reference_sound_speed()).epsilon(1e-14));
  CHECK(q.E0_J_kg == g.E0_J_kg);
  CHECK(q.E_iv_J_kg == g.E_iv_J_kg);
  CHECK(q.E_cv_J_kg == g.E_cv_J_kg);
  // Same P/rho0 at the same compression and specific energy when b/omega is unaffected (u = 0):
  // P = A mu + B mu^2 scales with rho0.
  CHECK(pressure(sio2, 1.2 * 2650.0, 0.0) / 2650.0 == Approx(pressure(gran, 1.2 * 2680.0, 0.0) / 2680.0).epsilon(1e-14));
}

TEST_CASE("Tillotson: by name from JSON, overridable by value, bad sets refused", "[eos][tillotson][config]") {
  const auto eos = from_json(R"({"type": "tillotson", "material": "sio2"})");
  CHECK(eos->name() == "tillotson");
  CHECK(eos->reference_density() == 2650.0);
  const auto stiffer = from_json(R"({"type": "tillotson", "material": "sio2", "A_Pa": 3.6e10, "expanded_cold_B": "drop"})");
  const auto& t = dynamic_cast<const TillotsonEos&>(*stiffer);
  CHECK(t.parameters().A_Pa == 3.6e10);
  CHECK(t.parameters().B_Pa == find_tillotson_material("sio2")->B_Pa);
  CHECK(t.expanded_cold_b() == ExpandedColdB::drop);
  // Negative or non-physical values name the parameter, the JSON pointer and the allowed range.
  CHECK_THROWS_WITH(from_json(R"({"type": "tillotson", "material": "sio2", "A_Pa": -1})"),
                    Catch::Contains("/target/material/eos/A_Pa") && Catch::Contains("(0, 1e+13]"));
  CHECK_THROWS_WITH(from_json(R"({"type": "tillotson", "material": "granite", "E_cv_J_kg": 1e6})"),
                    Catch::Contains("E_cv_J_kg") && Catch::Contains("E_iv_J_kg"));
  CHECK_THROWS_WITH(from_json(R"({"type": "tillotson", "material": "granite", "alpha": -5})"),
                    Catch::Contains("/alpha") && Catch::Contains("[0, 100]"));
  CHECK_THROWS_WITH(from_json(R"({"type": "tillotson", "material": "quartzite"})"),
                    Catch::Contains("/material") && Catch::Contains("sio2"));
  CHECK_THROWS_WITH(from_json(R"({"type": "tillotson", "material": "sio2", "A": 1e10})"),
                    Catch::Contains("/A: unknown key"));
  // Without a material every parameter is required.
  CHECK_THROWS_WITH(from_json(R"({"type": "tillotson", "rho0_kg_m3": 2000})"), Catch::Contains("/a: expected a number (required)"));
  // The same limits hold for sets built in code.
  TillotsonParameters bad = *find_tillotson_material("basalt");
  bad.E0_J_kg = 0.0;
  CHECK_THROWS_WITH(TillotsonEos(bad), Catch::Contains("E0_J_kg") && Catch::Contains("(0, 1e+12]"));
}
