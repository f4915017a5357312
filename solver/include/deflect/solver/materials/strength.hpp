#pragma once
// Strength models (PHYSICS.md §3): the shear modulus and the yield stress of a material as
// functions of pressure, damage and distension. The models only evaluate constitutive laws; the
// Jaumann stress rate and the radial return live in the solid stages (solver/src/solid/).
// Evaluated once per material group over an index list, never switched on per particle.
#include "deflect/solver/config.hpp"
#include "deflect/solver/materials/registry.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <memory>
#include <span>
#include <string>

namespace deflect::solver {

/// Per-particle inputs of a strength model, indexed like the particle store.
struct StrengthInput {
  const double* pressure;    // [Pa] the damage- and porosity-modified bulk pressure
  const double* damage;      // [1] scalar damage D in [0, 1]
  const double* distension;  // [1] alpha = 1 / (1 - phi) >= 1
};

class StrengthModel {
 public:
  virtual ~StrengthModel() = default;
  virtual std::string name() const = 0;
  /// The resolved parameters, in the Material JSON's keys and units.
  virtual nlohmann::json to_json() const = 0;
  /// G [Pa] of the listed particles.
  virtual void shear_modulus(StrengthInput in, double* shear_modulus_Pa, std::span<const std::uint32_t> indices) const = 0;
  /// Y [Pa] (von Mises equivalent stress sqrt(3 J2) at yield) of the listed particles.
  virtual void yield_stress(StrengthInput in, double* yield_Pa, std::span<const std::uint32_t> indices) const = 0;
  /// Shear modulus of the intact, non-porous material [Pa] (for set-up and time-step estimates).
  virtual double intact_shear_modulus() const = 0;
};

/// Elastic-perfectly plastic with a constant yield stress: Y = Y_Pa (1 - phi), G = G_Pa (1 - phi).
struct VonMisesParameters {
  double Y_Pa = 0.0;  // yield stress of the solid matrix
  double G_Pa = 0.0;  // shear modulus of the solid matrix
};

/// Collins et al. (2004) / iSALE "ROCK" pressure-dependent yield with intact and damaged branches.
struct CollinsParameters {
  double Y_s0_Pa = 1e7;     // intact cohesion (yield at zero pressure)
  double Y_d0_Pa = 1e5;     // damaged cohesion
  double G_s0_Pa = 1e10;    // intact shear modulus
  double G_d0_Pa = 1e8;     // damaged shear modulus
  double Y_M_Pa = 3.5e9;    // von Mises limit of the intact branch at high pressure
  double mu_intact = 1.2;   // [1] intact coefficient of internal friction
  double mu_damaged = 0.6;  // [1] damaged coefficient of internal friction
};

/// Y_i = Y_s0 + mu_i P' / (1 + mu_i P' / (Y_M - Y_s0)), P' = max(P, 0).
double collins_intact_yield(const CollinsParameters& p, double pressure_Pa);
/// Y_d = min(Y_i, Y_d0 + mu_d P').
double collins_damaged_yield(const CollinsParameters& p, double pressure_Pa);
/// Y = [(1 - D) Y_i + D Y_d] / alpha (the paper's n = n0 (1 - phi) scaling).
double collins_yield(const CollinsParameters& p, double pressure_Pa, double damage, double distension);
/// G = [(1 - D) G_s0 + D G_d0] / alpha.
double collins_shear_modulus(const CollinsParameters& p, double damage, double distension);

class VonMisesStrength final : public StrengthModel {
 public:
  explicit VonMisesStrength(VonMisesParameters parameters);
  std::string name() const override { return "von_mises"; }
  nlohmann::json to_json() const override;
  void shear_modulus(StrengthInput in, double* G, std::span<const std::uint32_t> indices) const override;
  void yield_stress(StrengthInput in, double* Y, std::span<const std::uint32_t> indices) const override;
  double intact_shear_modulus() const override { return p_.G_Pa; }
  const VonMisesParameters& parameters() const { return p_; }

 private:
  VonMisesParameters p_;
};

class CollinsStrength final : public StrengthModel {
 public:
  explicit CollinsStrength(CollinsParameters parameters);
  std::string name() const override { return "collins"; }
  nlohmann::json to_json() const override;
  void shear_modulus(StrengthInput in, double* G, std::span<const std::uint32_t> indices) const override;
  void yield_stress(StrengthInput in, double* Y, std::span<const std::uint32_t> indices) const override;
  double intact_shear_modulus() const override { return p_.G_s0_Pa; }
  const CollinsParameters& parameters() const { return p_; }

 private:
  CollinsParameters p_;
};

/// Reads {"model": "none" | "von_mises" | "collins", parameters...}; nullptr for "none" (a fluid).
/// Refuses negative moduli, Y_d0 > Y_s0, G_d0 > G_s0 and Y_M <= Y_s0 with the parameter's name and
/// the allowed range; unknown keys are refused.
/// Strength models by name: "von_mises", "collins" (and "none").
using StrengthRegistry = ModelRegistry<StrengthModel>;
StrengthRegistry& strength_registry();
std::unique_ptr<StrengthModel> strength_from_json(ConfigSection section);

}  // namespace deflect::solver
