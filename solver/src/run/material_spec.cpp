// The run spec's material blocks (the shared "Material JSON" contract, read by material_from_json).
#include "run/run_problem.hpp"

#include "deflect/solver/materials/material.hpp"

namespace deflect::solver::run {

Material material_from_spec(ConfigSection section, const RunSpec&) { return material_from_json(section); }

}  // namespace deflect::solver::run
