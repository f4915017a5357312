#pragma once
// A material = an EOS + a strength model + a damage model + a porosity model, each chosen by name
// from the Material JSON (the shared contract; docs/solid.md). A null model means "none": a
// material with no strength, damage or porosity is a fluid and follows the hydro path unchanged.
#include "deflect/solver/config.hpp"
#include "deflect/solver/eos.hpp"
#include "deflect/solver/materials/damage.hpp"
#include "deflect/solver/materials/porosity.hpp"
#include "deflect/solver/materials/strength.hpp"

#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <utility>

namespace deflect::solver {

struct Material {
  Material() = default;
  /// `{"gas", std::make_unique<IdealGasEos>(1.4)}` builds a fluid; the models default to none.
  Material(std::string name_, std::unique_ptr<EquationOfState> eos_, std::unique_ptr<StrengthModel> strength_ = nullptr,
           std::unique_ptr<WeibullDamage> damage_ = nullptr, std::unique_ptr<StrainAlphaPorosity> porosity_ = nullptr)
      : name(std::move(name_)),
        eos(std::move(eos_)),
        strength(std::move(strength_)),
        damage(std::move(damage_)),
        porosity(std::move(porosity_)) {}

  std::string name;
  std::unique_ptr<EquationOfState> eos;
  std::unique_ptr<StrengthModel> strength;        // null: no shear strength (fluid)
  std::unique_ptr<WeibullDamage> damage;          // null: no damage and no tensile cut-off
  std::unique_ptr<StrainAlphaPorosity> porosity;  // null: non-porous

  /// Whether the solid stages (stress, damage, porosity) act on this material.
  bool is_solid() const { return strength || damage || porosity; }
  /// alpha0 = 1 / (1 - phi0); 1 without porosity.
  double initial_distension() const { return porosity ? porosity->parameters().alpha0() : 1.0; }
  /// Bulk density of the unstressed material, rho_s0 (1 - phi0) [kg/m^3]: with it the mass of a
  /// body of volume V is V rho_s0 (1 - phi0). 0 when the EOS has no reference density.
  double initial_density() const { return eos ? eos->reference_density() / initial_distension() : 0.0; }
};

/// Reads {"name", "eos": {...}, "strength": {...}, "damage": {...}, "porosity": {...}}; absent
/// model sections mean "none". Every error names the file, the JSON pointer and the allowed range.
Material material_from_json(ConfigSection section);

/// The resolved material (every parameter, defaults filled in) in the same layout.
nlohmann::json to_json(const Material& material);

}  // namespace deflect::solver
