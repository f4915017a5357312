#pragma once
// Weibull flaws, crack growth and the tensile cut-offs of damaged material (PHYSICS.md §4).
// Scalar (isotropic) damage D in [0, 1]; tensor damage is not built. The model evaluates
// constitutive laws only; the integration of D^(1/3) and of the activation strain lives in the
// solid stages (solver/src/solid/).
#include "deflect/solver/config.hpp"
#include "deflect/solver/materials/registry.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <span>
#include <string>

namespace deflect::solver {

enum class ActivationStrain {
  pseudo_plastic_strain,  // largest principal value of the strain integrated from the strain rate
  tensile_strain,         // largest principal stress of sigma = S - P I divided by Young's modulus
};

struct WeibullParameters {
  double k_per_m3 = 5e30;             // Weibull k: flaws per m^3 at unit activation strain (5e24 cm^-3)
  double m = 9.0;                     // [1] Weibull exponent
  double P_min_Pa = -1e6;             // intact tensile limit (negative)
  double P_d_min_Pa = -1e2;           // damaged tensile limit (negative or 0), |P_d_min| <= |P_min|
  ActivationStrain activation = ActivationStrain::pseudo_plastic_strain;
  double crack_speed_fraction = 0.4;  // [1] c_g: crack speed / longitudinal sound speed
  double flaws_per_particle = 10.0;   // [1] N_f: damage reaches 1 when k V eps^m = N_f active flaws
  std::uint64_t seed = 1;             // flaw draws depend on (seed, particle id) only
};

/// P = max(P_min, (1 - D) P_s) + max(P_d_min, D P_s): compression passes unchanged; tension is
/// carried by the intact fraction up to P_min and by the damaged fraction up to P_d_min.
double damaged_pressure(double solid_pressure_Pa, double damage, double P_min_Pa, double P_d_min_Pa);

/// Activation strain of the weakest flaw of a particle of volume V: the first event of the Poisson
/// process n(eps) = k V eps^m, eps_min = (X / (k V))^(1/m), X ~ Exp(1) drawn from a hash of
/// (seed, particle id) - independent of rank count and particle order.
double weakest_flaw_strain(const WeibullParameters& p, double volume_m3, std::uint64_t seed, std::int64_t particle_id);

/// Largest damage the active flaws allow at activation strain `strain`: 0 below the weakest flaw,
/// else min(1, max(1, k V eps^m) / N_f).
double damage_limit(const WeibullParameters& p, double strain, double weakest_flaw, double volume_m3);

/// A uniform deviate in (0, 1) from (seed, id): splitmix64 of the pair.
double hashed_uniform(std::uint64_t seed, std::int64_t id);

class WeibullDamage {
 public:
  explicit WeibullDamage(WeibullParameters parameters);
  const WeibullParameters& parameters() const { return p_; }
  nlohmann::json to_json() const;
  /// pressure[i] <- damaged_pressure(pressure[i], damage[i]) for the listed particles.
  void limit_pressure(double* pressure_Pa, const double* damage, std::span<const std::uint32_t> indices) const;

 private:
  WeibullParameters p_;
};

/// Reads {"model": "none" | "weibull", ...}; nullptr for "none". Refuses P_min > 0, P_d_min > 0 and
/// |P_d_min| > |P_min| with the parameter's name and the allowed range.
/// Damage models by name: "weibull" (and "none").
using DamageRegistry = ModelRegistry<WeibullDamage>;
DamageRegistry& damage_registry();
std::unique_ptr<WeibullDamage> damage_from_json(ConfigSection section);

}  // namespace deflect::solver
