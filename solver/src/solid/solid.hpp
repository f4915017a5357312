#pragma once
// Solid-mechanics pair loop and per-particle stages (internal to solver/). The constitutive laws
// live in deflect/solver/materials/; these functions only iterate.
#include "deflect/solver/hydro.hpp"
#include "deflect/solver/kernel.hpp"
#include "deflect/solver/materials/material.hpp"
#include "deflect/solver/neighbours.hpp"
#include "deflect/solver/particles.hpp"
#include "deflect/solver/simulation.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <span>

namespace deflect::solver::solid {

using Matrix3 = Eigen::Matrix3d;

inline Matrix3 to_matrix(const SymTensor& s) {
  Matrix3 m;
  m << s[0], s[3], s[4], s[3], s[1], s[5], s[4], s[5], s[2];
  return m;
}
inline SymTensor to_sym(const Matrix3& m) {
  return {m(0, 0), m(1, 1), m(2, 2), 0.5 * (m(0, 1) + m(1, 0)), 0.5 * (m(0, 2) + m(2, 0)), 0.5 * (m(1, 2) + m(2, 1))};
}
/// sqrt(3 J2) = sqrt(3/2 S:S), the von Mises equivalent stress of a deviatoric tensor.
inline double von_mises(const SymTensor& s) {
  const double ss = s[0] * s[0] + s[1] * s[1] + s[2] * s[2] + 2.0 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5]);
  return std::sqrt(1.5 * ss);
}

/// Momentum, energy and continuity with the full stress sigma = S - P I, pair damage coupling,
/// Monaghan-Gingold viscosity and the optional Gray-Monaghan-Swift artificial stress, plus the
/// velocity gradient -sum_j V_j v_ij (x) grad W_ij and its correction matrix. Pairwise symmetric:
/// momentum and total energy are conserved by the semi-discrete equations.
/// Reads position, velocity, mass, h, density, pressure, sound speed, deviatoric stress, damage
/// (owned and ghosts); writes acceleration, energy rate, density rate, velocity divergence, max
/// viscous signal and velocity gradient of owned particles.
void solid_derivatives(ParticleStore& store, const PairList& pairs, const Kernel& kernel, const NumericsConfig& numerics);

/// Deviatoric stress rate (Jaumann), activation strain rate, crack growth rate and volumetric
/// strain rate of the listed particles of one material. Reads the velocity gradient, G, c_l, h,
/// S, D, rho, P, the activation strain, the flaws; writes the four rates.
void material_rates(ParticleStore& store, const Material& material, std::span<const std::uint32_t> members,
                    const NumericsConfig& numerics, double kernel_extent);

/// Weakest flaw strain and flaw volume of every listed particle that has none yet.
void seed_flaws(ParticleStore& store, const WeibullDamage& damage, std::span<const std::uint32_t> members);

}  // namespace deflect::solver::solid
