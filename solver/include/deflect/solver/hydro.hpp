#pragma once
// Hydrodynamic pair kernels and per-particle stages. Each function states what it reads and
// writes; none of them knows about ranks or ghosts beyond the owned/ghost split of the store.
#include "deflect/solver/kernel.hpp"
#include "deflect/solver/neighbours.hpp"
#include "deflect/solver/particles.hpp"

namespace deflect::solver {

/// Monaghan–Gingold artificial viscosity with h defined as in kernel.hpp (support = extent * h):
/// mu_ij = h_ij v_ij.r_ij / (r_ij^2 + eps h_ij^2) when v_ij.r_ij < 0, else 0;
/// Pi_ij = (-C_l cbar mu_ij + C_q mu_ij^2) / rhobar.
struct ViscosityParameters {
  double linear = 1.0;     // C_l (Monaghan's alpha); the paper's Spheral runs used 1.5 with their h
  double quadratic = 2.0;  // C_q (Monaghan's beta); the paper used 0.75
  double epsilon = 0.01;   // softening of mu near r = 0
};

/// rho_i = m_i W(0, h_i) + sum_j m_j W(r_ij, h_i) for owned particles.
/// Reads position, mass, smoothing length; writes density.
void sum_density(ParticleStore& store, const PairList& pairs, const Kernel& kernel);

/// Momentum, energy and continuity equations in the symmetric pairwise form with the symmetric
/// kernel W(r, (h_i + h_j)/2): every pair contributes equal and opposite momentum, and the sum of
/// m (v.a + du/dt) over the pairs vanishes, so momentum and energy are conserved by the
/// semi-discrete equations exactly.
/// Reads position, velocity, mass, h, density, pressure, sound speed; writes acceleration,
/// energy rate, density rate, velocity divergence, max viscous signal of owned particles.
void hydro_derivatives(ParticleStore& store, const PairList& pairs, const Kernel& kernel,
                       const ViscosityParameters& viscosity);

/// h_i = nodes_per_h (m_i / rho_i)^(1/3), changed by at most `max_ratio` per call, kept in
/// [h_min, h_max]. Reads mass, density; writes smoothing length of owned particles.
void update_smoothing_length(ParticleStore& store, double nodes_per_h, double max_ratio, double h_min, double h_max);

}  // namespace deflect::solver
