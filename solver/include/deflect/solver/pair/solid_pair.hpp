#pragma once
// Two-particle terms of solid mechanics (PHYSICS.md §1 with sigma = S - P I), pure functions of
// the two particles' state and the pair geometry:
//   dv_i/dt = sum_j m_j [A_i + A_j + T_ij - Pi_ij I] grad_i W_ij,   A = (f_ij S - P I) / rho^2
//   du_i/dt = -sum_j m_j v_ij . (A_i + T_ij/2 - Pi_ij I/2) grad_i W_ij
// The same pair factors enter i's and j's equations, so every pair exchanges equal and opposite
// momentum and the pair's work on the two sums to zero (the artificial stress T and the viscosity
// Pi split their work half and half).
#include "deflect/solver/hydro.hpp"
#include "deflect/solver/particles.hpp"

#include <algorithm>
#include <cmath>

namespace deflect::solver::pair {

/// s g for a symmetric tensor s (xx yy zz xy xz yz) and a vector g.
inline Vec3 symmetric_times(const SymTensor& s, const Vec3& g) {
  return {s[0] * g[0] + s[3] * g[1] + s[4] * g[2], s[3] * g[0] + s[1] * g[1] + s[5] * g[2],
          s[4] * g[0] + s[5] * g[1] + s[2] * g[2]};
}

/// One particle's side of a solid pair, formed once per particle per evaluation.
struct SolidSide {
  Vec3 v = Vec3::Zero();         // [m/s]
  double m = 0.0;                // [kg]
  double rho = 0.0;              // [kg/m^3]
  double volume = 0.0;           // [m^3] m / rho
  double c = 0.0;                // [m/s] bulk sound speed (viscosity)
  double P_over_rho2 = 0.0;      // P / rho^2
  SymTensor S_over_rho2{};       // S / rho^2
  double damage = 0.0;           // D in [0, 1]
};

struct SolidPairTerms {
  Vec3 v_ij = Vec3::Zero();             // [m/s] v_i - v_j
  Vec3 force_per_mass2 = Vec3::Zero();  // a_i += m_j F, a_j -= m_i F
  double energy_i = 0.0;                // du_i -= m_j energy_i
  double energy_j = 0.0;                // du_j -= m_i energy_j
  double work = 0.0;                    // v_ij . grad_i W_ij; drho_i += m_j work, drho_j += m_i work
  double mu = 0.0;                      // mu_ij <= 0
};

/// Artificial stress (Gray, Monaghan & Swift 2001): R_i and R_j with `artificial_weight` =
/// (W(r, h_ij) / W(dp, h_ij))^n; nullptr when off. Forced inline: called once per pair in the
/// hottest loop, where the compiler's size heuristic declines.
[[gnu::always_inline]] inline SolidPairTerms solid_pair(const SolidSide& a, const SolidSide& b, const Vec3& r_ij,
                                                        double r2, double r, double h_ij, const Vec3& grad_w,
                                                        const ViscosityParameters& viscosity,
                                                        const SymTensor* artificial_i = nullptr,
                                                        const SymTensor* artificial_j = nullptr,
                                                        double artificial_weight = 0.0) {
  SolidPairTerms t;
  t.v_ij = a.v - b.v;
  const double vr = t.v_ij.dot(r_ij);
  const auto [pi_ij, mu] = monaghan_gingold(viscosity, vr, r2, h_ij, a.c, b.c, a.rho, b.rho);
  t.mu = mu;

  // Pair damage coupling: a damaged pair transmits no deviatoric tension. When the pair's normal
  // stress along r_ij is tensile, the deviatoric parts are scaled by 1 - max(D_i, D_j); in
  // compression a damaged pair keeps its (damaged-branch) shear stress and its pressure.
  double coupling = 1.0;
  const double d_max = std::max(a.damage, b.damage);
  if (d_max > 0.0 && r > 0.0) {
    const Vec3 e = r_ij / r;
    const double normal =
        e.dot(symmetric_times(a.S_over_rho2, e) + symmetric_times(b.S_over_rho2, e)) - (a.P_over_rho2 + b.P_over_rho2);
    if (normal > 0.0) coupling = 1.0 - std::min(d_max, 1.0);
  }
  const Vec3 A_i = coupling * symmetric_times(a.S_over_rho2, grad_w) - a.P_over_rho2 * grad_w;
  const Vec3 A_j = coupling * symmetric_times(b.S_over_rho2, grad_w) - b.P_over_rho2 * grad_w;
  Vec3 shared = -pi_ij * grad_w;  // pair terms whose work is split half and half
  if (artificial_i != nullptr) {
    shared += artificial_weight * (symmetric_times(*artificial_i, grad_w) + symmetric_times(*artificial_j, grad_w));
  }
  t.force_per_mass2 = A_i + A_j + shared;
  const Vec3 half_shared = 0.5 * shared;
  t.energy_i = t.v_ij.dot(A_i + half_shared);
  t.energy_j = t.v_ij.dot(A_j + half_shared);
  t.work = t.v_ij.dot(grad_w);
  return t;
}

}  // namespace deflect::solver::pair
