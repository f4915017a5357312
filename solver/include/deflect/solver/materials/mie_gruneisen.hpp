#pragma once
// Mie-Grueneisen equation of state referenced to the principal Hugoniot of a linear shock
// velocity - particle velocity relation U_s = C0 + s u_p, with rho Gamma = rho0 Gamma0
// (PHYSICS.md §2; the form of LS-DYNA's *EOS_GRUNEISEN with a = 0, and of Spheral's and
// Karamelo's shock EOS). With mu = rho/rho0 - 1:
//   compression (mu >= 0): P = rho0 C0^2 mu [1 + (1 - Gamma0/2) mu] / [1 - (s - 1) mu]^2 + Gamma0 rho0 u
//   expansion   (mu <  0): P = rho0 C0^2 mu + Gamma0 rho0 u
// P and c^2 are continuous at mu = 0 (both branches have slope rho0 C0^2 there).
#include "deflect/solver/config.hpp"
#include "deflect/solver/eos.hpp"

#include <memory>
#include <string>

namespace deflect::solver {

struct MieGruneisenParameters {
  std::string name;
  double rho0_kg_m3 = 0.0;  // reference density
  double C0_m_s = 0.0;      // U_s intercept (bulk sound speed of the reference state)
  double s = 0.0;           // [1] dU_s/du_p
  double gamma0 = 0.0;      // [1] Grueneisen parameter at rho0
  std::string source;       // where the numbers come from
};

/// Refuses negative or non-physical sets with the parameter's name and its allowed range
/// (std::invalid_argument): rho0 > 0, C0 > 0, 0 <= s <= 5, 0 <= gamma0 <= 10.
void validate(const MieGruneisenParameters& p);

class MieGruneisenEos final : public EquationOfState {
 public:
  /// c is floored at c_min_fraction * C0 (deep tension drives c^2 below zero).
  explicit MieGruneisenEos(MieGruneisenParameters parameters, double c_min_fraction = 0.01);

  std::string name() const override { return "mie_gruneisen"; }
  void evaluate(EosInput in, EosOutput out, std::span<const std::uint32_t> indices) const override;
  double reference_density() const override { return p_.rho0_kg_m3; }
  /// Analytic P and derivatives. The Hugoniot's pole at (s - 1) mu = 1 is never reached: beyond
  /// mu_cap (where 1 - (s - 1) mu = 0.2, a compression far outside the fit's validity) the
  /// cold curve continues along its tangent, so P and c^2 stay finite and continuous.
  ThermoPoint thermo(double density, double specific_energy) const override;
  double reference_sound_speed() const override { return p_.C0_m_s; }
  double gruneisen(double density, double specific_energy) const override;  // Gamma0 rho0 / rho

  const MieGruneisenParameters& parameters() const { return p_; }
  double compression_cap() const { return mu_cap_; }  // mu beyond which the tangent is used (inf if s <= 1)
  double min_sound_speed() const { return c_min_; }  // [m/s]

 private:
  /// Cold (u = 0) pressure rho0 C0^2 f(mu) and its mu-derivative on the compressed branch.
  void compressed_cold(double mu, double& pressure, double& dP_dmu) const;

  MieGruneisenParameters p_;
  double mu_cap_;
  double c_min_;  // [m/s]
};

/// Reads {"type": "mie_gruneisen", "material": "aluminium_6061", <overrides: "rho0_kg_m3",
/// "C0_m_s", "s", "gamma0">, "c_min_fraction"}. Without "material" every parameter is required.
std::unique_ptr<MieGruneisenEos> mie_gruneisen_from_json(ConfigSection& section);

}  // namespace deflect::solver
