#pragma once
// Two-particle terms of the gas dynamics (pure functions of the two particles' state and the
// pair geometry): Monaghan-Gingold viscosity on velocities optionally reconstructed to the pair
// midpoint, the symmetric momentum/energy/continuity factors and Price's conductivity.
#include "deflect/solver/hydro.hpp"

#include <cmath>

namespace deflect::solver::pair {

/// One particle's side of a gas pair, read once per particle per sweep.
struct GasSide {
  Vec3 v = Vec3::Zero();    // [m/s]
  double m = 0.0;           // [kg]
  double rho = 0.0;         // [kg/m^3]
  double P_over_rho2 = 0.0; // [m^5/(kg s^2)] P / rho^2
  double P = 0.0;           // [Pa]
  double c = 0.0;           // [m/s]
  double u = 0.0;           // [J/kg]
  double spacing = 0.0;     // [m] (m/rho)^(1/3), only with reconstruction
  const Eigen::Matrix3d* grad_v = nullptr;  // [1/s], only with reconstruction
};

/// What a pair gives to i and j, per unit of the partner's mass.
struct GasPairTerms {
  Vec3 force_per_mass2 = Vec3::Zero();  // a_i -= m_j F, a_j += m_i F
  double energy_i = 0.0;                // du_i += m_j energy_i
  double energy_j = 0.0;                // du_j += m_i energy_j
  double work = 0.0;                    // v_ij . grad_i W_ij; drho_i += m_j work, drho_j += m_i work
  double mu = 0.0;                      // mu_ij <= 0 (viscous signal)
};

/// Forced inline: called once per pair in the hottest loop of the gas sweep.
[[gnu::always_inline]] inline GasPairTerms gas_pair(const GasSide& a, const GasSide& b, const Vec3& r_ij, double r2, double r, double h_ij,
                             const Vec3& grad_w, const ViscosityParameters& viscosity) {
  const Vec3 v_ij = a.v - b.v;
  const double vr = v_ij.dot(r_ij);
  // The viscosity sees the velocities reconstructed to the midpoint, the work term the particles'
  // own: any symmetric Pi_ij keeps momentum and energy exact.
  double vr_viscous = vr;
  if (viscosity.reconstruction) {
    const Vec3 slope_i = *a.grad_v * r_ij;  // dv along the pair, from i's gradient
    const Vec3 slope_j = *b.grad_v * r_ij;
    double phi = reconstruction_limiter(slope_i.dot(r_ij), slope_j.dot(r_ij));
    // Particles closer than their mean spacing keep full viscosity (against interpenetration).
    const double spacing = 0.5 * (a.spacing + b.spacing);
    const double eta = r / h_ij, eta_crit = spacing / h_ij;
    if (eta < eta_crit) phi *= std::exp(-std::pow((eta - eta_crit) / 0.2, 2));
    const Vec3 v_hat_ij = v_ij - 0.5 * phi * (slope_i + slope_j);
    vr_viscous = v_hat_ij.dot(r_ij);
  }
  const auto [pi_ij, mu] = monaghan_gingold(viscosity, vr_viscous, r2, h_ij, a.c, b.c, a.rho, b.rho);
  GasPairTerms t;
  t.force_per_mass2 = (a.P_over_rho2 + b.P_over_rho2 + pi_ij) * grad_w;
  t.work = v_ij.dot(grad_w);
  // Conductive heat flux per unit m_i m_j, antisymmetric: m_i gains what m_j loses.
  double heat = 0.0;
  const ConductivityParameters& conductivity = viscosity.conductivity;
  if (conductivity.alpha > 0.0) {
    const double rho_bar = 0.5 * (a.rho + b.rho);
    const double signal = conductivity.signal == ConductivitySignal::pressure
                              ? std::sqrt(std::abs(a.P - b.P) / rho_bar)
                              : (r > 0.0 ? std::abs(vr) / r : 0.0);
    const double rhat_grad_w = r > 0.0 ? r_ij.dot(grad_w) / r : 0.0;  // dW/dr <= 0
    heat = conductivity.alpha * signal * (a.u - b.u) * rhat_grad_w / rho_bar;
  }
  t.energy_i = (a.P_over_rho2 + 0.5 * pi_ij) * t.work + heat;
  t.energy_j = (b.P_over_rho2 + 0.5 * pi_ij) * t.work - heat;
  t.mu = mu;
  return t;
}

}  // namespace deflect::solver::pair
