#pragma once
// The strain-alpha porous compaction model (Wuennemann, Collins & Melosh 2006; Collins, Melosh &
// Wuennemann 2011; PHYSICS.md §5). The distension alpha = 1/(1 - phi) is a function of the most
// compressive volumetric strain reached so far, so compaction is irreversible and alpha never grows:
//   elastic      eps >= eps_e:        alpha = alpha0
//   exponential  eps_x <= eps < eps_e: alpha = alpha0 exp(kappa (eps - eps_e))
//   power law    eps_c <= eps < eps_x: alpha = 1 + (alpha_x - 1) ((eps_c - eps)/(eps_c - eps_x))^2
//   compacted    eps < eps_c:          alpha = 1
// with eps_c = eps_x + 2 (1 - alpha_x)/(kappa alpha_x), so alpha and d alpha/d eps are continuous.
// (The elastic regime keeps alpha constant: the porous elastic wave speed equals the matrix one.)
#include "deflect/solver/config.hpp"
#include "deflect/solver/materials/registry.hpp"

#include <nlohmann/json.hpp>

#include <memory>

namespace deflect::solver {

struct StrainAlphaParameters {
  double porosity = 0.0;      // [1] initial phi0 in [0, 1)
  double eps_e = -1.88e-4;    // [1] elastic volumetric strain limit (negative: compaction)
  double kappa = 0.9;         // [1] exponential compaction rate
  double eps_x = 0.0;         // [1] end of the exponential regime (< eps_e); see porosity_from_json
  double gruneisen_s0 = 0.0;  // [1] Gamma of the matrix for the thermal correction (0: none)
  double c_s0_m_s = 0.0;      // matrix reference sound speed of the thermal correction

  double alpha0() const { return 1.0 / (1.0 - porosity); }
  double alpha_x() const;     // distension at eps_x
  double eps_c() const;       // full compaction strain
};

/// alpha(eps) on the loading curve above.
double strain_alpha_distension(const StrainAlphaParameters& p, double volumetric_strain);

class StrainAlphaPorosity {
 public:
  explicit StrainAlphaPorosity(StrainAlphaParameters parameters);
  const StrainAlphaParameters& parameters() const { return p_; }
  nlohmann::json to_json() const;
  /// Volumetric strain rate that drives compaction: div v minus the thermal expansion part,
  /// div v - (Gamma / c_s0^2) du/dt (zero correction when gruneisen_s0 = 0).
  double compaction_strain_rate(double velocity_divergence_per_s, double energy_rate_W_kg) const;

 private:
  StrainAlphaParameters p_;
};

/// Reads {"model": "none" | "strain_alpha", "porosity", "eps_e", "kappa", "eps_x", "gruneisen_s0",
/// "c_s0_m_s"}; nullptr for "none". Porosity outside [0, 1) is refused with its name and range.
/// eps_x defaults to the strain where alpha_x = (1 + alpha0)/2 (halfway compacted); a zero
/// porosity gives nullptr (nothing to compact). `reference_sound_speed` fills c_s0_m_s when absent.
/// Porosity models by name: "strain_alpha" (and "none"); the reader also gets the matrix's
/// reference sound speed [m/s] (the default c_s0 of the compaction model).
using PorosityRegistry = ModelRegistry<StrainAlphaPorosity, double>;
PorosityRegistry& porosity_registry();
std::unique_ptr<StrainAlphaPorosity> porosity_from_json(ConfigSection section, double reference_sound_speed_m_s);

}  // namespace deflect::solver
