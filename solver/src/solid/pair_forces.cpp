// The solid pair loop: PHYSICS.md §1 with sigma = S - P I.
//   dv_i/dt = sum_j m_j [A_i + A_j + T_ij - Pi_ij I] grad_i W_ij,   A = (f_ij S - P I) / rho^2
//   du_i/dt = -sum_j m_j v_ij . (A_i + T_ij/2 - Pi_ij I/2) grad_i W_ij
// The same pair factors enter i's and j's equations, so every pair exchanges equal and opposite
// momentum and the pair's work on the two particles sums to zero: total energy is conserved by
// the semi-discrete equations (the artificial stress T and the viscosity Pi split their work
// half and half, as the viscosity does in hydro.cpp).
#include "solid.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <vector>

namespace deflect::solver::solid {

namespace {

/// Gray, Monaghan & Swift (2001) eq. 2.4-2.7: R = -eps sum over tensile principal stresses of
/// sigma_a / rho^2 e_a e_a^T. Zero for a state without tension.
Matrix3 artificial_stress(const SymTensor& S, double P, double rho, double epsilon) {
  Matrix3 sigma = to_matrix(S);
  sigma.diagonal().array() -= P;
  Eigen::SelfAdjointEigenSolver<Matrix3> eigen;
  eigen.computeDirect(sigma);
  Matrix3 R = Matrix3::Zero();
  for (int a = 0; a < 3; ++a) {
    const double s = eigen.eigenvalues()[a];
    if (s > 0.0) R -= (epsilon * s / (rho * rho)) * eigen.eigenvectors().col(a) * eigen.eigenvectors().col(a).transpose();
  }
  return R;
}

}  // namespace

void solid_derivatives(ParticleStore& store, const PairList& pairs, const Kernel& kernel, const NumericsConfig& numerics) {
  const std::size_t n = store.n_owned();
  const std::size_t n_all = store.size();
  const auto& x = store.get<field::Position>();
  const auto& v = store.get<field::Velocity>();
  const auto& m = store.get<field::Mass>();
  const auto& h = store.get<field::SmoothingLength>();
  const auto& rho = store.get<field::Density>();
  const auto& P = store.get<field::Pressure>();
  const auto& c = store.get<field::SoundSpeed>();
  const auto& S = store.get<field::DeviatoricStress>();
  const auto& D = store.get<field::Damage>();
  auto& a = store.get<field::Acceleration>();
  auto& du = store.get<field::EnergyRate>();
  auto& drho = store.get<field::DensityRate>();
  auto& divv = store.get<field::VelocityDivergence>();
  auto& mu_max = store.get<field::MaxViscousSignal>();
  auto& grad_v = store.get<field::VelocityGradient>();
  std::fill(a.begin(), a.begin() + n, Vec3::Zero());
  std::fill(du.begin(), du.begin() + n, 0.0);
  std::fill(drho.begin(), drho.begin() + n, 0.0);
  std::fill(mu_max.begin(), mu_max.begin() + n, 0.0);
  std::fill(grad_v.begin(), grad_v.begin() + n, Matrix3::Zero());
  std::vector<Matrix3> correction(n, Matrix3::Zero());

  // Each particle's stress term sigma / rho^2 split into deviatoric and pressure parts, and its
  // artificial stress, for owned particles and ghosts alike (ghosts carry S, P, rho, D).
  std::vector<Matrix3> dev_term(n_all);
  std::vector<double> pressure_term(n_all);
  for (std::size_t i = 0; i < n_all; ++i) {
    const double inv_rho2 = 1.0 / (rho[i] * rho[i]);
    dev_term[i] = to_matrix(S[i]) * inv_rho2;
    pressure_term[i] = P[i] * inv_rho2;
  }
  const auto& as = numerics.artificial_stress;
  const bool use_artificial_stress = as.epsilon > 0.0;
  std::vector<Matrix3> R;
  if (use_artificial_stress) {
    R.resize(n_all);
    for (std::size_t i = 0; i < n_all; ++i) R[i] = artificial_stress(S[i], P[i], rho[i], as.epsilon);
  }

  const double extent = kernel.extent();
  const auto& visc = numerics.viscosity;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const std::uint32_t i = pairs.first[k], j = pairs.second[k];
    const Vec3 r_ij = x[i] - x[j];
    const double r2 = r_ij.squaredNorm();
    const double h_ij = 0.5 * (h[i] + h[j]);
    if (r2 >= extent * extent * h_ij * h_ij) continue;
    const double r = std::sqrt(r2);
    const Vec3 grad_w = r_ij * kernel.gradient_factor(r, h_ij);  // grad_i W_ij
    const Vec3 v_ij = v[i] - v[j];
    const double vr = v_ij.dot(r_ij);

    const auto [pi_ij, mu] = monaghan_gingold(visc, vr, r2, h_ij, c[i], c[j], rho[i], rho[j]);

    // Pair damage coupling: a damaged pair transmits no deviatoric tension. When the pair's
    // normal stress along r_ij is tensile, the deviatoric parts are scaled by 1 - max(D_i, D_j);
    // in compression a damaged pair keeps its (damaged-branch) shear stress and its pressure.
    double coupling = 1.0;
    const double d_max = std::max(D[i], D[j]);
    if (d_max > 0.0 && r > 0.0) {
      const Vec3 e = r_ij / r;
      const double normal = e.dot((dev_term[i] + dev_term[j]) * e) - (pressure_term[i] + pressure_term[j]);
      if (normal > 0.0) coupling = 1.0 - std::min(d_max, 1.0);
    }
    Matrix3 A_i = coupling * dev_term[i];
    A_i.diagonal().array() -= pressure_term[i];
    Matrix3 A_j = coupling * dev_term[j];
    A_j.diagonal().array() -= pressure_term[j];

    Matrix3 shared = Matrix3::Zero();  // pair terms whose work is split half and half
    shared.diagonal().array() -= pi_ij;
    if (use_artificial_stress) {
      const double dp = h_ij / numerics.nodes_per_h;  // the particle spacing h refers to
      const double f = kernel.value(r, h_ij) / kernel.value(dp, h_ij);
      shared += std::pow(f, as.exponent) * (R[i] + R[j]);
    }

    const Vec3 force_per_mass2 = (A_i + A_j + shared) * grad_w;
    const Vec3 half_shared = 0.5 * (shared * grad_w);
    if (i < n) {
      a[i] += m[j] * force_per_mass2;
      du[i] -= m[j] * v_ij.dot(A_i * grad_w + half_shared);
      drho[i] += m[j] * v_ij.dot(grad_w);
      mu_max[i] = std::max(mu_max[i], -mu);
      const double volume_j = m[j] / rho[j];
      grad_v[i] -= volume_j * v_ij * grad_w.transpose();
      correction[i] -= volume_j * r_ij * grad_w.transpose();
    }
    if (j < n) {
      a[j] -= m[i] * force_per_mass2;
      du[j] -= m[i] * v_ij.dot(A_j * grad_w + half_shared);
      drho[j] += m[i] * v_ij.dot(grad_w);
      mu_max[j] = std::max(mu_max[j], -mu);
      const double volume_i = m[i] / rho[i];
      grad_v[j] -= volume_i * v_ij * grad_w.transpose();
      correction[j] -= volume_i * r_ij * grad_w.transpose();
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    divv[i] = -drho[i] / rho[i];
    // The raw sum equals (true gradient) M_i; undo M_i where it is well conditioned (a full
    // neighbourhood has M ~ I; a particle with almost no neighbours keeps the raw estimate).
    if (numerics.correct_velocity_gradient) {
      const double det = correction[i].determinant();
      if (std::isfinite(det) && det > 0.1) grad_v[i] = grad_v[i] * correction[i].inverse();
    }
  }
}

}  // namespace deflect::solver::solid
