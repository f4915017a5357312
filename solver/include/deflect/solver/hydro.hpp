#pragma once
// Hydrodynamic pair kernels and per-particle stages. Each function states what it reads and
// writes; none of them knows about ranks or ghosts beyond the owned/ghost split of the store.
#include "deflect/solver/kernel.hpp"
#include "deflect/solver/neighbours.hpp"
#include "deflect/solver/numerics.hpp"
#include "deflect/solver/pair_loop.hpp"
#include "deflect/solver/particles.hpp"

#include <algorithm>

namespace deflect::solver {

/// Van Leer-type limiter of the reconstruction (Rosswog 2020, eq. 21): Phi = max(0, min(1,
/// 4A/(1+A)^2)) with A the ratio of the two particles' velocity slopes along the pair; 1 where the
/// slopes agree, 0 where they differ in sign or by a large factor (a discontinuity).
inline double reconstruction_limiter(double slope_i, double slope_j) {
  if (slope_j == 0.0) return slope_i == 0.0 ? 1.0 : 0.0;
  const double A = slope_i / slope_j;
  if (A <= 0.0) return 0.0;
  return std::min(1.0, 4.0 * A / ((1.0 + A) * (1.0 + A)));
}

/// The pair's viscous term: Pi_ij [m^5/(kg s^2), the Pi of the momentum equation] and mu_ij [m/s]. Both are zero for a receding pair (vr = v_ij.r_ij >= 0). Shared by the gas and the
/// solid pair loops so the two cannot drift apart.
struct ViscousTerm {
  double pi = 0.0;
  double mu = 0.0;
};
// Evaluated for every pair and then selected, without a branch: whether a pair approaches is a
// coin toss for the branch predictor, and a mispredicted branch costs more than the arithmetic.
[[gnu::always_inline]] inline ViscousTerm monaghan_gingold(const ViscosityParameters& viscosity, double vr, double r2,
                                                           double h_ij, double c_i, double c_j, double rho_i,
                                                           double rho_j) {
  const double mu = h_ij * vr / (r2 + viscosity.epsilon * h_ij * h_ij);
  const double c_bar = 0.5 * (c_i + c_j);
  const double rho_bar = 0.5 * (rho_i + rho_j);
  const double pi = (-viscosity.linear * c_bar * mu + viscosity.quadratic * mu * mu) / rho_bar;
  const bool approaching = vr < 0.0;
  return {approaching ? pi : 0.0, approaching ? mu : 0.0};
}

/// Linearly corrected velocity gradient of owned particles, (grad v)_ab = dv_a/dx_b:
///   G_i = [sum_j V_j (v_j - v_i) (x) grad_i W_ij] [sum_j V_j (x_j - x_i) (x) grad_i W_ij]^-1, V_j = m_j/rho_j,
/// exact for a linear velocity field (the uncorrected sum where the correction matrix is singular).
/// Reads position, velocity, mass, h, density; writes VelocityGradient of owned particles.
PairCounts velocity_gradients(ParticleStore& store, const PairList& pairs, const Kernel& kernel,
                              ActiveParticles active = {});

/// Which form of a gas sweep runs: the batch (pair/gas_pair_batch.hpp), several pairs per
/// instruction, where it applies (an AVX2 host; for the force sweep, no reconstruction and no
/// conductivity), else the scalar sweep; or the scalar sweep always (the tests' reference). Both
/// give the same numbers bit for bit.
enum class GasPairEngine { batched, scalar };

/// rho_i = m_i W(0, h_i) + sum_j m_j W(r_ij, h_i) for owned particles.
/// Reads position, mass, smoothing length; writes density.
PairCounts sum_density(ParticleStore& store, const PairList& pairs, const Kernel& kernel,
                       GasPairEngine engine = GasPairEngine::batched);

// Every pair sweep takes the (skin-enlarged) pair list and returns what it counted of it
// (pair_loop.hpp, PairCounts).

/// Momentum, energy and continuity equations in the symmetric pairwise form with the symmetric
/// kernel W(r, (h_i + h_j)/2): every pair contributes equal and opposite momentum, and the sum of
/// m (v.a + du/dt) over the pairs vanishes, so momentum and energy are conserved by the
/// semi-discrete equations exactly.
/// Reads position, velocity, mass, h, density, pressure, sound speed (and specific energy when
/// viscosity.conductivity is on); writes acceleration, energy rate, density rate, velocity divergence,
/// max viscous signal of owned particles.
/// With `active` selecting some particles, only theirs are written (individual time steps).
/// `exchange`, if given, records every visited pair's momentum and energy exchange (time bins).
PairCounts hydro_derivatives(ParticleStore& store, const PairList& pairs, const Kernel& kernel,
                             const ViscosityParameters& viscosity, ActiveParticles active = {},
                             PairExchange* exchange = nullptr, GasPairEngine engine = GasPairEngine::batched);

/// h_i = nodes_per_h (m_i / rho_i)^(1/3), changed by at most `max_ratio` per call, kept in
/// [h_min, h_max]. Reads mass, density; writes smoothing length of owned particles.
void update_smoothing_length(ParticleStore& store, double nodes_per_h, double max_ratio, double h_min, double h_max);

}  // namespace deflect::solver
