#include "deflect/solver/materials/material_table.hpp"

#include <algorithm>

namespace deflect::solver {

namespace {

// configs/materials/tillotson.csv, converted from the paper's cgs table there
// (1 dyne/cm^2 = 0.1 Pa, 1 erg/g = 1e-4 J/kg). tests/materials compares these rows with the CSV.
std::vector<TillotsonParameters> build_tillotson_table() {
  std::vector<TillotsonParameters> table = {
      //  name       rho0    a    b     A [Pa]   B [Pa]   alpha beta E0 [J/kg] E_iv     E_cv
      {"basalt", 2700.0, 0.5, 1.5, 2.67e10, 2.67e10, 5.0, 5.0, 4.87e8, 4.72e6, 1.82e7},
      {"granite", 2680.0, 0.5, 1.3, 1.80e10, 1.80e10, 5.0, 5.0, 1.60e7, 3.50e6, 1.80e7},
      {"pumice", 2327.0, 0.5, 1.5, 2.67e10, 2.67e10, 5.0, 5.0, 4.87e8, 4.72e6, 1.82e7},
      {"aluminium", 2700.0, 0.5, 1.63, 7.52e10, 6.5e10, 5.0, 5.0, 5.0e6, 3.0e6, 1.39e7},
  };
  // The asteroid's SiO2 at rho0 = 2650 kg/m^3 (the paper's LEOS/ANEOS SiO2 tables are not open).
  // Granite is the closest open Tillotson set (a quartz-feldspar rock, rho0 within 1.1%). It is
  // moved to rho0 = 2650 at the same wave speeds: A and B scale with rho0 (c0 = sqrt(A/rho0)
  // and the Hugoniot in (U_s, u_p) stay those of granite) and the specific energies stay, so
  // the vaporisation thresholds per kilogram are unchanged. docs/materials.md explains the choice.
  TillotsonParameters sio2 = table[1];
  const double density_ratio = 2650.0 / sio2.rho0_kg_m3;  // [1]
  sio2.name = "sio2";
  sio2.rho0_kg_m3 = 2650.0;
  sio2.A_Pa *= density_ratio;
  sio2.B_Pa *= density_ratio;
  table.push_back(sio2);
  return table;
}

std::vector<MieGruneisenParameters> build_mie_gruneisen_table() {
  return {
      {"aluminium_6061", 2703.0, 5240.0, 1.40, 1.97,
       "Steinberg 1996, Equation of state and strength properties of selected materials, UCRL-MA-106439 (6061-T6)"},
      {"aluminium_2024", 2785.0, 5328.0, 1.338, 2.0,
       "Steinberg 1996, UCRL-MA-106439 (2024-T4)"},
      {"copper", 8930.0, 3940.0, 1.489, 2.02, "Steinberg 1996, UCRL-MA-106439 (OFHC copper)"},
      // Melosh 1989 (Impact Cratering, table AII.2) gives rho0, C0 and s for granite; no measured
      // Gamma0 comes with it, so Gamma0 = 1.5 ~ 2s - 1 (Dugdale-MacDonald estimate) is assumed.
      {"granite", 2630.0, 3680.0, 1.24, 1.5,
       "Melosh 1989, Impact Cratering, table AII.2 (rho0, C0, s); Gamma0 = 1.5 assumed (~ 2s - 1)"},
  };
}

template <class Row>
const Row* find_by_name(const std::vector<Row>& table, const std::string& name) {
  const auto it = std::find_if(table.begin(), table.end(), [&](const Row& row) { return row.name == name; });
  return it == table.end() ? nullptr : &*it;
}

template <class Row>
std::vector<std::string> names_of(const std::vector<Row>& table) {
  std::vector<std::string> names;
  for (const auto& row : table) names.push_back(row.name);
  return names;
}

}  // namespace

const std::vector<TillotsonParameters>& tillotson_materials() {
  static const std::vector<TillotsonParameters> table = build_tillotson_table();
  return table;
}

const std::vector<MieGruneisenParameters>& mie_gruneisen_materials() {
  static const std::vector<MieGruneisenParameters> table = build_mie_gruneisen_table();
  return table;
}

const TillotsonParameters* find_tillotson_material(const std::string& name) {
  return find_by_name(tillotson_materials(), name);
}

const MieGruneisenParameters* find_mie_gruneisen_material(const std::string& name) {
  return find_by_name(mie_gruneisen_materials(), name);
}

std::vector<std::string> tillotson_material_names() { return names_of(tillotson_materials()); }
std::vector<std::string> mie_gruneisen_material_names() { return names_of(mie_gruneisen_materials()); }

}  // namespace deflect::solver
