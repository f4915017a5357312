#pragma once
// The per-particle stages of a material group (the particles of one material on this rank), in
// PHYSICS.md's order. The time loop calls them once per group; they read and write the particle
// store only, never call MPI, and split the group over threads (results independent of the split).
#include "deflect/solver/materials/material.hpp"
#include "deflect/solver/numerics.hpp"
#include "deflect/solver/particles.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace deflect::solver {

inline Eigen::Matrix3d to_matrix(const SymTensor& s) {
  Eigen::Matrix3d m;
  m << s[0], s[3], s[4], s[3], s[1], s[5], s[4], s[5], s[2];
  return m;
}
inline SymTensor to_sym(const Eigen::Matrix3d& m) {
  return {m(0, 0), m(1, 1), m(2, 2), 0.5 * (m(0, 1) + m(1, 0)), 0.5 * (m(0, 2) + m(2, 0)), 0.5 * (m(1, 2) + m(2, 1))};
}
/// sqrt(3 J2) = sqrt(3/2 S:S), the von Mises equivalent stress of a deviatoric tensor.
inline double von_mises(const SymTensor& s) {
  const double ss = s[0] * s[0] + s[1] * s[1] + s[2] * s[2] + 2.0 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5]);
  return std::sqrt(1.5 * ss);
}

/// The state after a stage: distension from the strain history -> EOS at the matrix density ->
/// damage-modified pressure -> P/alpha -> strength (G, Y, radial return of S, c_l). `committed`
/// (end of step) also accumulates the plastic strain and the compaction history and records the
/// kick state of S. `matrix_density` is scratch sized to the owned particles.
void update_material_group(ParticleStore& store, const Material& material, std::span<const std::uint32_t> members,
                           bool committed, std::vector<double>& matrix_density);

/// Deviatoric stress rate (Jaumann), activation strain rate, crack growth rate and volumetric
/// strain rate of the group. Reads the velocity gradient, G, c_l, h, S, D, rho, P, the activation
/// strain, the flaws; writes the four rates.
void material_group_rates(ParticleStore& store, const Material& material, std::span<const std::uint32_t> members,
                          const NumericsConfig& numerics, double kernel_extent);

/// Weakest flaw strain and flaw volume of every listed particle that has none yet.
void seed_flaws(ParticleStore& store, const WeibullDamage& damage, std::span<const std::uint32_t> members);

}  // namespace deflect::solver
