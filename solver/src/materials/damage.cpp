#include "deflect/solver/materials/damage.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace deflect::solver {

double damaged_pressure(double solid_pressure_Pa, double damage, double P_min_Pa, double P_d_min_Pa) {
  const double D = std::clamp(damage, 0.0, 1.0);
  return std::max(P_min_Pa, (1.0 - D) * solid_pressure_Pa) + std::max(P_d_min_Pa, D * solid_pressure_Pa);
}

double hashed_uniform(std::uint64_t seed, std::int64_t id) {
  // splitmix64 (Steele, Lea & Flood 2014) applied twice, so nearby ids and seeds decorrelate.
  auto mix = [](std::uint64_t z) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  const std::uint64_t bits = mix(mix(seed) ^ static_cast<std::uint64_t>(id));
  // 53 random bits, shifted off 0 so the logarithm of the deviate is finite.
  return (static_cast<double>(bits >> 11) + 0.5) * 0x1.0p-53;
}

double weakest_flaw_strain(const WeibullParameters& p, double volume_m3, std::uint64_t seed, std::int64_t particle_id) {
  const double X = -std::log(hashed_uniform(seed, particle_id));  // Exp(1)
  return std::pow(X / (p.k_per_m3 * volume_m3), 1.0 / p.m);
}

double damage_limit(const WeibullParameters& p, double strain, double weakest_flaw, double volume_m3) {
  if (!(strain >= weakest_flaw) || strain <= 0.0) return 0.0;
  const double active = std::max(1.0, p.k_per_m3 * volume_m3 * std::pow(strain, p.m));
  return std::min(1.0, active / p.flaws_per_particle);
}

WeibullDamage::WeibullDamage(WeibullParameters parameters) : p_(parameters) {
  if (!(p_.P_min_Pa <= 0.0)) throw std::invalid_argument("weibull: P_min_Pa must be in (-inf, 0]");
  if (!(p_.P_d_min_Pa <= 0.0 && p_.P_d_min_Pa >= p_.P_min_Pa))
    throw std::invalid_argument("weibull: P_d_min_Pa must be in [P_min_Pa, 0]");
  if (!(p_.k_per_m3 > 0.0 && p_.m > 0.0)) throw std::invalid_argument("weibull: k_per_m3 and m must be positive");
}

nlohmann::json WeibullDamage::to_json() const {
  return {{"model", "weibull"},
          {"k_per_m3", p_.k_per_m3},
          {"m", p_.m},
          {"P_min_Pa", p_.P_min_Pa},
          {"P_d_min_Pa", p_.P_d_min_Pa},
          {"activation", p_.activation == ActivationStrain::tensile_strain ? "tensile_strain" : "pseudo_plastic_strain"},
          {"crack_speed_fraction", p_.crack_speed_fraction},
          {"flaws_per_particle", p_.flaws_per_particle},
          {"seed", p_.seed}};
}

void WeibullDamage::limit_pressure(double* pressure_Pa, const double* damage, std::span<const std::uint32_t> indices) const {
  for (const auto i : indices) pressure_Pa[i] = damaged_pressure(pressure_Pa[i], damage[i], p_.P_min_Pa, p_.P_d_min_Pa);
}

namespace {
std::unique_ptr<WeibullDamage> read_weibull(ConfigSection& s) {
  WeibullParameters p;
  p.k_per_m3 = s.number("k_per_m3", p.k_per_m3, 0.0, 1e60, false);
  p.m = s.number("m", p.m, 1.0, 100.0);
  p.P_min_Pa = s.number("P_min_Pa", -1e15, 0.0);
  p.P_d_min_Pa = s.number("P_d_min_Pa", -1e15, 0.0);
  p.activation = s.choice("activation", "pseudo_plastic_strain", {"pseudo_plastic_strain", "tensile_strain"}) ==
                         "tensile_strain"
                     ? ActivationStrain::tensile_strain
                     : ActivationStrain::pseudo_plastic_strain;
  p.crack_speed_fraction = s.number("crack_speed_fraction", p.crack_speed_fraction, 0.0, 1.0, false);
  p.flaws_per_particle = s.number("flaws_per_particle", p.flaws_per_particle, 1.0, 1e6);
  p.seed = static_cast<std::uint64_t>(s.integer("seed", static_cast<long>(p.seed), 0, 9007199254740991L));
  s.finish();
  if (p.P_d_min_Pa < p.P_min_Pa) {
    std::ostringstream range;
    range << "a number in [P_min_Pa = " << p.P_min_Pa << ", 0] (|P_d_min_Pa| <= |P_min_Pa|)";
    s.fail("P_d_min_Pa", range.str());
  }
  return std::make_unique<WeibullDamage>(p);
}
}  // namespace

DamageRegistry& damage_registry() {
  static DamageRegistry registry = [] {
    DamageRegistry r;
    r.add("weibull", read_weibull);
    return r;
  }();
  return registry;
}

std::unique_ptr<WeibullDamage> damage_from_json(ConfigSection s) { return damage_registry().create(s); }

}  // namespace deflect::solver
