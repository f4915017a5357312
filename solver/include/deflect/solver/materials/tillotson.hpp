#pragma once
// The Tillotson (1962) equation of state for solids over all four regimes (PHYSICS.md §2):
// compressed, cold expanded, hot expanded, and the linear blend between incipient (E_iv) and
// complete (E_cv) vaporisation. Evaluated with its analytic derivatives, so c^2 is exact.
#include "deflect/solver/config.hpp"
#include "deflect/solver/eos.hpp"

#include <memory>
#include <string>

namespace deflect::solver {

/// One Tillotson parameter set, SI units (the CSV and the paper give cgs; see material_table.hpp).
struct TillotsonParameters {
  std::string name;
  double rho0_kg_m3 = 0.0;  // reference density
  double a = 0.0;           // [1]
  double b = 0.0;           // [1]
  double A_Pa = 0.0;        // bulk modulus-like linear coefficient
  double B_Pa = 0.0;        // quadratic coefficient
  double alpha = 0.0;       // [1] expanded-state decay of the cold term
  double beta = 0.0;        // [1]
  double E0_J_kg = 0.0;     // energy scale of omega = 1 + u / (E0 eta^2)
  double E_iv_J_kg = 0.0;   // incipient vaporisation
  double E_cv_J_kg = 0.0;   // complete vaporisation
};

/// What the cold expanded branch (mu < 0, u <= E_iv, and the P_c end of the blend) keeps:
/// classic = (a + b/omega) rho u + A mu + B mu^2 (Tillotson 1962; Melosh 1989);
/// drop    = (a + b/omega) rho u + A mu, without B mu^2 (after Saito et al. 2008), which removes
///           the spurious stiffening of strongly stretched cold material. Both are continuous at
///           mu = 0 in P and in c^2, because B mu^2 and its derivative vanish there.
enum class ExpandedColdB { classic, drop };

/// Where stretched cold material stops carrying its cold pressure. For mu < 0 the cold branch P_c
/// (alone, and at the P_c end of the vaporisation blend) is scaled by
///   f(eta) = clamp((eta - eta_zero) / (eta_min - eta_zero), 0, 1),
/// so it falls linearly from full at eta_min to 0 at eta_zero and below: Melosh (1989, appendix II)
/// drops the cold pressure below ~0.8 rho0, and SWIFT's planetary Tillotson (Kegerreis et al. 2019)
/// ramps it this way so that P stays continuous. Without it the blend between a vapour-like
/// P_e ~ a rho u and a cold P_c ~ A mu ~ -A makes dP/du ~ A / (E_cv - E_iv) at any low density, a
/// Grueneisen parameter (1/rho) dP/du of 10^2-10^3 near rho -> 0 that explicit steps cannot follow
/// (docs/materials.md). eta_min = 0: off (the classic form).
struct ColdExpansionCut {
  double eta_min = 0.0;   // [1] rho/rho0 below which P_c is scaled down; 0 = off
  double eta_zero = 0.0;  // [1] rho/rho0 at and below which P_c = 0; 0 <= eta_zero < eta_min <= 1
  bool on() const { return eta_min > 0.0; }
  /// f(eta) and df/deta.
  double factor(double eta) const;
  double slope(double eta) const;
};

/// Refuses negative or non-physical sets with the parameter's name and its allowed range
/// (std::invalid_argument). Ranges: rho0 > 0; a, b >= 0 with a + b > 0; A > 0; B >= 0;
/// alpha, beta >= 0; E0 > 0; 0 < E_iv < E_cv.
void validate(const TillotsonParameters& p);

class TillotsonEos final : public EquationOfState {
 public:
  /// c is floored at c_min_fraction * c0 with c0 = sqrt(A / rho0): strongly stretched cold
  /// states have c^2 <= 0 in the Tillotson form, which no time step can follow.
  /// Refuses a cut outside 0 <= eta_zero < eta_min <= 1 (std::invalid_argument).
  explicit TillotsonEos(TillotsonParameters parameters, ExpandedColdB expanded_cold_b = ExpandedColdB::classic,
                        double c_min_fraction = 0.01, ColdExpansionCut cold_cut = {});

  std::string name() const override { return "tillotson"; }
  void evaluate(EosInput in, EosOutput out, std::span<const std::uint32_t> indices) const override;
  double reference_density() const override { return p_.rho0_kg_m3; }
  /// Analytic P, dP/drho|_u, dP/du|_rho. Negative u is evaluated as u = 0 (omega must stay
  /// positive; the integrator's energy error is not turned into a pressure).
  ThermoPoint thermo(double density, double specific_energy) const override;
  double reference_sound_speed() const override;  // c0 = sqrt(A / rho0)

  const TillotsonParameters& parameters() const { return p_; }
  ExpandedColdB expanded_cold_b() const { return expanded_cold_b_; }
  const ColdExpansionCut& cold_cut() const { return cold_cut_; }
  double min_sound_speed() const { return c_min_; }  // [m/s]

 private:
  TillotsonParameters p_;
  ExpandedColdB expanded_cold_b_;
  ColdExpansionCut cold_cut_;
  double c_min_;  // [m/s]
};

/// Reads {"type": "tillotson", "material": "sio2", <overrides: "rho0_kg_m3", "a", "b", "A_Pa",
/// "B_Pa", "alpha", "beta", "E0_J_kg", "E_iv_J_kg", "E_cv_J_kg">, "expanded_cold_B":
/// "classic"|"drop", "c_min_fraction", "cold_cut_eta_min", "cold_cut_eta_zero"}. Without "material" every parameter is required. The caller
/// (EosRegistry::create) calls finish().
std::unique_ptr<TillotsonEos> tillotson_from_json(ConfigSection& section);

}  // namespace deflect::solver
