#pragma once
// Named EOS parameter sets compiled into the solver, so a run needs no data file. The Tillotson
// rows are configs/materials/tillotson.csv (a test compares them), plus the derived "sio2" set of
// the asteroid; the Mie-Grueneisen rows carry their sources. docs/materials.md tabulates both.
#include "deflect/solver/materials/mie_gruneisen.hpp"
#include "deflect/solver/materials/tillotson.hpp"

#include <string>
#include <vector>

namespace deflect::solver {

/// basalt, granite, pumice, aluminium (the CSV's rows, in its order), then sio2.
const std::vector<TillotsonParameters>& tillotson_materials();
/// aluminium_6061, aluminium_2024, copper, granite.
const std::vector<MieGruneisenParameters>& mie_gruneisen_materials();

/// nullptr when the name is unknown.
const TillotsonParameters* find_tillotson_material(const std::string& name);
const MieGruneisenParameters* find_mie_gruneisen_material(const std::string& name);

std::vector<std::string> tillotson_material_names();
std::vector<std::string> mie_gruneisen_material_names();

}  // namespace deflect::solver
